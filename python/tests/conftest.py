"""Shared fixtures of the Python module's tests: small meshes built with
numpy, the command line and the sample data (tests skip when missing)."""
import os
import pathlib
import shutil

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def box_hexahedra(n=6, scale=(1.0, 0.8, 0.6)):
    """An n x n x n block of hexahedra (VTK point order), its points and a
    smooth point scalar, built independently of tetcast."""
    axis = np.linspace(0.0, 1.0, n + 1)
    z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")  # i fastest
    points = np.stack([x.ravel() * scale[0], y.ravel() * scale[1], z.ravel() * scale[2]], axis=1)
    idx = np.arange((n + 1) ** 3).reshape(n + 1, n + 1, n + 1)  # [k, j, i]
    c = idx[:-1, :-1, :-1]
    s1, s2 = 1, n + 1
    s3 = (n + 1) ** 2
    hexes = np.stack([c, c + s1, c + s1 + s2, c + s2, c + s3, c + s3 + s1, c + s3 + s1 + s2, c + s3 + s2],
                     axis=-1).reshape(-1, 8)
    scalar = np.sin(3 * points[:, 0]) * np.cos(2 * points[:, 1]) + points[:, 2]
    return points, hexes, scalar


@pytest.fixture(scope="session")
def box():
    return box_hexahedra()


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("TETCAST_CLI") or shutil.which("tetcast")
    for candidate in (path, ROOT / "build" / "tetcast"):
        if candidate and os.access(str(candidate), os.X_OK):
            return str(candidate)
    pytest.skip("the tetcast command line is not built (set TETCAST_CLI)")


def data_dir():
    return pathlib.Path(os.environ.get("TETCAST_DATA") or ROOT.parent / "shared" / "data")


@pytest.fixture(scope="session")
def bluntfin():
    d = data_dir() / "bluntfin"
    if not (d / "bluntfinxyz.bin").exists() or not (d / "bluntfinq.bin").exists():
        pytest.skip(f"Blunt Fin sample missing in {d}")
    return d / "bluntfinxyz.bin", d / "bluntfinq.bin"


def exr_pixels(path):
    """An EXR file's bytes with its capture date (the writer's clock) blanked:
    equal results mean equal headers and equal pixel data."""
    import re
    return re.sub(rb"(capDate\0string\0)(....)(.{19})", rb"\1\2" + b"0" * 19, pathlib.Path(path).read_bytes(),
                  count=1, flags=re.S)


def cell_counts(info):
    """{VTK cell name: count} from the cell_types list of Mesh.info() (the
    document of `tetcast info`)."""
    return {t["name"]: t["count"] for t in info["cell_types"]}
