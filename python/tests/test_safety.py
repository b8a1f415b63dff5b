"""What the module must get right around a render: Ctrl-C, outputs that are
whole or absent, arguments that would silently mean something else, and the
conveniences that make images show as they are."""
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import tetcast
from conftest import ROOT, box_hexahedra

CHILD_ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))


def run_python(code, **kwargs):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env=CHILD_ENV, timeout=300, **kwargs)


# ---------------------------------------------------------------- Ctrl-C
def test_ctrl_c_stops_a_long_render():
    """SIGINT during a render that takes seconds raises KeyboardInterrupt
    within a fraction of a second (it used to wait for the render to end),
    and the mesh renders again afterwards."""
    child = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
        import sys, time, tetcast
        mesh = tetcast.demo(threads=1)
        print("rendering", flush=True)
        try:
            tetcast.render(mesh, size=2000, isa="scalar", threads=1)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
        image = tetcast.render(mesh, size=16)
        print("again", image.shape, flush=True)
        """)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=CHILD_ENV)
    try:
        assert child.stdout.readline().strip() == "rendering"
        time.sleep(0.5)  # well inside the render (seconds on one thread)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        line = child.stdout.readline().strip()
        elapsed = time.monotonic() - sent
        out, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
    assert line == "interrupted", err
    assert elapsed < 1.5, f"KeyboardInterrupt {elapsed:.2f} s after SIGINT"
    assert "again (16, 16, 4)" in out, err
    assert child.returncode == 0, err


# ---------------------------------------------------------------- outputs
@pytest.fixture(scope="module")
def small_image():
    return tetcast.render(tetcast.demo(), size=(48, 40))


@pytest.mark.parametrize("name", ["full.png", "full.exr"])
def test_save_on_a_full_disk_raises_and_leaves_nothing(tmp_path, name):
    """Beyond the file size limit (as on a full disk) save raises
    tetcast.Error with the reason and leaves no file and no temporary (a PNG
    came out empty, without an error). Python ignores SIGXFSZ, so the write
    fails with EFBIG."""
    target = tmp_path / name
    r = run_python(f"""
        import resource, tetcast
        image = tetcast.render(tetcast.demo(), size=128)
        resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))
        try:
            tetcast.save(image, {str(target)!r})
        except tetcast.Error as e:
            print("error:", e)
        """)
    assert f"error: {target}: cannot write: File too large" in r.stdout, r.stdout + r.stderr
    assert list(tmp_path.iterdir()) == []


def test_save_refuses_what_is_not_a_regular_file(tmp_path, small_image):
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    with pytest.raises(tetcast.Error, match="it is a FIFO"):
        tetcast.save(small_image, fifo)
    assert pathlib.Path(fifo).is_fifo()
    link = tmp_path / "null.png"
    link.symlink_to("/dev/null")
    with pytest.raises(tetcast.Error, match="the link leads to /dev/null, a character device"):
        tetcast.save(small_image, link)
    assert link.is_symlink() and pathlib.Path("/dev/null").is_char_device()
    # A link to a file is followed: the file is replaced, the link stays.
    (tmp_path / "real.png").write_bytes(b"old")
    good = tmp_path / "good.png"
    good.symlink_to("real.png")
    tetcast.save(small_image, good)
    assert good.is_symlink() and (tmp_path / "real.png").read_bytes()[1:4] == b"PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.png", "good.png", "null.png", "real.png"]


def test_a_nul_in_a_path_is_refused(tmp_path, small_image):
    """A path with a NUL character was cut at it (saving a.png for a.png\\0x)."""
    with pytest.raises(ValueError, match="NUL"):
        tetcast.save(small_image, str(tmp_path / "a.png\0.exr"))
    with pytest.raises(ValueError, match="NUL"):
        tetcast.load(str(tmp_path / "mesh.vtk\0.txt"))
    with pytest.raises(ValueError, match="NUL"):
        tetcast.render(tetcast.demo(), size=8, tf=str(tmp_path / "tf.txt\0"))
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- arguments
def test_size_strings():
    """size='64' gave a 6x4 image (the string taken as a sequence)."""
    mesh = tetcast.demo()
    assert tetcast.render(mesh, size="64").shape == (64, 64, 4)
    assert tetcast.render(mesh, size="40x24").shape == (24, 40, 4)
    for bad in ("6x4x2", "64 px", "", "x"):
        with pytest.raises(ValueError, match="size"):
            tetcast.render(mesh, size=bad)
    for bad in (64.5, True, (8.5, 8)):
        with pytest.raises(TypeError, match="size"):
            tetcast.render(mesh, size=bad)


def test_thread_counts_out_of_range_raise_value_error():
    """threads=2**40 raised pybind's TypeError listing the whole signature."""
    mesh = tetcast.demo()
    for call in (lambda: tetcast.render(mesh, size=8, threads=2**40), lambda: tetcast.demo(threads=2**40),
                 lambda: tetcast.Mesh(np.eye(4, 3), [[0, 1, 2, 3]], threads=2**40)):
        with pytest.raises(ValueError, match="threads: expected 0"):
            call()
    with pytest.raises(TypeError, match="threads"):
        tetcast.render(mesh, size=8, threads=1.5)


def test_camera_values_are_checked():
    mesh = tetcast.demo()
    for bad in (0, -1, float("nan")):
        with pytest.raises(ValueError, match="parallel_scale"):
            tetcast.render(mesh, size=8, position=(5, 5, 5), parallel_scale=bad)
    for bad in (0, -1):
        with pytest.raises(ValueError, match="unit_distance"):
            tetcast.render(mesh, size=8, unit_distance=bad)
    # The true reason, not "the perspective projection needs 0 < near < far".
    with pytest.raises(tetcast.Error, match=r"spans more than 1e12 \(far / near\)"):
        tetcast.render(mesh, size=8, position=(5, 5, 5), clipping_range=(0.001, 1e30))
    assert tetcast.render(mesh, size=8, position=(5, 5, 5), clipping_range=(0.001, 1e8)).shape == (8, 8, 4)


def test_mesh_third_argument_is_point_data():
    """As TetMesh::from_arrays(xyz, tets, scalars): Mesh(points, cells, s)
    renders s (it was taken as cell_types)."""
    points, hexes, scalar = box_hexahedra(3)
    tets = tetcast.Mesh(points, hexes, cell_types=12).tets.astype(np.int64)
    positional = tetcast.Mesh(points, tets, scalar)
    keyword = tetcast.Mesh(points, tets, point_data={"scalar": scalar})
    np.testing.assert_array_equal(positional.scalars, scalar)
    assert np.array_equal(tetcast.render(positional, size=32), tetcast.render(keyword, size=32))
    with pytest.raises(TypeError, match="cell_types="):
        tetcast.Mesh(points, hexes, 12)
    with pytest.raises(TypeError):
        tetcast.Mesh(points, hexes, None, None)  # the rest is keyword-only


def test_json_transfer_function_with_a_byte_order_mark(tmp_path):
    text = '{"ColorSpace": "RGB", "RGBPoints": [0, 0, 0, 1, 1, 1, 0, 0], "Points": [0, 0, 0.5, 0, 1, 1, 0.5, 0]}'
    plain, bom = tmp_path / "plain.json", tmp_path / "bom.json"
    plain.write_text(text)
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    mesh = tetcast.demo()
    assert np.array_equal(tetcast.render(mesh, size=24, tf=plain), tetcast.render(mesh, size=24, tf=bom))


# ---------------------------------------------------------------- info
def test_info_is_the_document_of_tetcast_info(cli, tmp_path):
    """Mesh.info() has every key of `tetcast info` with the same values
    (it lacked default_unit_distance, time_steps, ... and named others
    differently); it adds only what a Python mesh has."""
    points, hexes, scalar = box_hexahedra(4)
    path = tmp_path / "box.vtk"
    lines = ["# vtk DataFile Version 3.0", "box", "ASCII", "DATASET UNSTRUCTURED_GRID",
             f"POINTS {len(points)} double"] + [" ".join(repr(float(c)) for c in p) for p in points]
    lines += [f"CELLS {len(hexes)} {9 * len(hexes)}"] + ["8 " + " ".join(str(i) for i in h) for h in hexes]
    lines += [f"CELL_TYPES {len(hexes)}"] + ["12"] * len(hexes)
    lines += [f"POINT_DATA {len(points)}", "SCALARS s double 1", "LOOKUP_TABLE default"]
    lines += [repr(float(s)) for s in scalar]
    path.write_text("\n".join(lines) + "\n")
    cli_info = json.loads(subprocess.run([cli, "info", str(path)], capture_output=True, text=True,
                                         check=True).stdout)
    info = tetcast.load(path).info()
    extra = set(info) - set(cli_info)
    assert extra == {"source", "build_seconds", "prepare_seconds"}
    for key, value in cli_info.items():
        assert info[key] == value, key
    assert info["cell_types"] == [{"type": 12, "name": "hexahedron", "count": len(hexes)}]
    assert info["scalar"]["name"] == "s" and info["default_unit_distance"] > 0


def test_stats_are_the_document_of_stats_json(cli, tmp_path):
    stats_path = tmp_path / "stats.json"
    subprocess.run([cli, "render", "--demo", "--size", "32", "-o", str(tmp_path / "x.png"), "--stats-json",
                    str(stats_path)], check=True, capture_output=True)
    stats = tetcast.render(tetcast.demo(), size=32).stats
    assert set(stats) == set(json.loads(stats_path.read_text()))


# ---------------------------------------------------------------- conveniences
def test_version_is_the_project_version():
    declared = re.search(r"project\(tetcast VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text()).group(1)
    assert tetcast.__version__ == declared


def test_straight_and_composite_against_the_png(tmp_path):
    """Images are premultiplied: straight() divides by alpha, as the PNG
    writer does (read back by matplotlib, an independent decoder), and
    composite() puts the image over an opaque background."""
    plt_image = pytest.importorskip("matplotlib.image")
    image = tetcast.render(tetcast.demo(), size=(64, 48))
    path = tmp_path / "x.png"
    tetcast.save(image, path)
    png = plt_image.imread(str(path))  # straight RGBA in [0, 1]
    straight = image.straight()
    assert straight.shape == (48, 64, 4) and straight.dtype == np.float32
    alpha = image[..., 3]
    seen = alpha > 2 / 255  # where the 8-bit colour is not dominated by rounding
    assert seen.sum() > 100
    np.testing.assert_allclose(straight[..., :3][seen], png[..., :3][seen], atol=0.5 / 255 + 1e-6)
    np.testing.assert_allclose(straight[..., 3], png[..., 3], atol=0.5 / 255 + 1e-6)
    assert np.all(straight[alpha == 0] == 0)
    # Back to premultiplied where alpha > 0.
    np.testing.assert_allclose(straight[..., :3] * alpha[..., None], image[..., :3], atol=1e-6)
    background = (0.2, 0.4, 1.0)
    over = tetcast.composite(image, background)
    assert over.shape == (48, 64, 3)
    expected = np.asarray(image[..., :3], dtype=np.float64) + (1 - alpha[..., None]) * np.array(background)
    np.testing.assert_allclose(over, expected, atol=1e-6)
    np.testing.assert_allclose(tetcast.composite(image)[alpha == 0], 1.0)  # white by default
    with pytest.raises(ValueError):
        tetcast.composite(image, (1, 1))
