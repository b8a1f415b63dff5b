"""The Blunt Fin sample through load(), the docs example, the install."""
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import tetcast
from conftest import ROOT, data_dir, exr_pixels


def test_bluntfin_counts_and_image_equal_the_command_line(bluntfin, cli, tmp_path):
    xyz, q = bluntfin
    mesh = tetcast.load(xyz, q_file=q)
    info = mesh.info()
    # The paper's Table 1 (README of the data).
    assert (info["points"], info["tets"], info["triangles"], info["boundary_triangles"]) == \
        (40960, 187395, 381548, 13516)
    assert info["format"].startswith("PLOT3D")
    exr = tmp_path / "cli.exr"
    subprocess.run([cli, "render", str(xyz), "--q", str(q), "--size", "160x120", "-o", str(exr)],
                   check=True, capture_output=True)
    image = tetcast.render(mesh, size=(160, 120))
    tetcast.save(image, tmp_path / "python.exr")
    assert exr_pixels(tmp_path / "python.exr") == exr_pixels(exr)
    pressure = tetcast.load(xyz, q_file=q, scalar="pressure")
    assert pressure.scalar_name != mesh.scalar_name or not np.array_equal(pressure.scalars, mesh.scalars)
    with pytest.raises(tetcast.Error):
        tetcast.load(xyz, q_file=q, scalar="no-such-quantity")


def test_docs_example_runs(bluntfin, tmp_path):
    text = (ROOT / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/python.md has no python example"
    (tmp_path / "example.py").write_text(blocks[0])
    env = dict(os.environ, MPLBACKEND="Agg", TETCAST_DATA=str(data_dir()))
    done = subprocess.run([sys.executable, "example.py"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "187395 tets" in done.stdout
    assert (tmp_path / "bluntfin_views.png").stat().st_size > 10000
    assert (tmp_path / "bluntfin_top.png").exists()


def test_cmake_install_gives_an_importable_package(tmp_path):
    build = os.environ.get("TETCAST_BUILD_DIR")
    if not build:
        pytest.skip("TETCAST_BUILD_DIR is not set (ctest sets it)")
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", build, "--prefix", str(prefix)], check=True, capture_output=True)
    init = list(prefix.glob("lib/python3*/*-packages/tetcast/__init__.py"))
    assert len(init) == 1, list(prefix.rglob("tetcast"))
    package = init[0].parent
    assert (package / "__init__.pyi").exists() and (package / "py.typed").exists()
    assert list(package.glob("_tetcast*.so"))
    env = dict(os.environ, PYTHONPATH=str(package.parent))
    code = "import tetcast, sys; print(tetcast.__file__); m = tetcast.demo(); print(tetcast.render(m, size=8).shape)"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [str(package / "__init__.py"), "(8, 8, 4)"]
