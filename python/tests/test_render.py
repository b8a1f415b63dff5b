"""Images from Python against the command line's, threads, orbit, files."""
import json
import math
import subprocess
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import tetcast
from conftest import exr_pixels


@pytest.fixture(scope="module")
def mesh(box):
    points, hexes, scalar = box
    return tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": scalar})


@pytest.fixture(scope="module")
def tet_mesh(mesh, box):
    """The box's tets as (M, 4) arrays."""
    return tetcast.Mesh(mesh.points, mesh.tets, point_data={"s": box[2]})


@pytest.fixture(scope="module")
def vtk_file(tet_mesh, box, tmp_path_factory):
    """The box's tets written by meshio (not by tetcast) as binary legacy VTK."""
    meshio = pytest.importorskip("meshio")
    path = tmp_path_factory.mktemp("cli") / "box.vtk"
    meshio.write(str(path), meshio.Mesh(tet_mesh.points, [("tetra", tet_mesh.tets.astype(np.int64))],
                                        point_data={"s": box[2]}), file_format="vtk", binary=True)
    return path


CASES = [
    dict(view_dir=(-1, -1, -1), size=(96, 80)),
    dict(view_dir=(0.3, -1, 0.2), up=(0, 0, 1), zoom=1.5, size=(64, 64), integrator="paper",
         scalar_range=(-0.5, 1.2), unit_distance=0.5, background=(0.1, 0.2, 0.3, 1.0), isa="scalar"),
]


def cli_args(case):
    args = ["--view-dir", ",".join(map(str, case["view_dir"])), "--size", "%dx%d" % case["size"]]
    for key, flag in [("zoom", "--zoom"), ("integrator", "--integrator"), ("unit_distance", "--unit-distance"),
                      ("isa", "--isa")]:
        if key in case:
            args += [flag, str(case[key])]
    for key, flag in [("up", "--up"), ("scalar_range", "--scalar-range"), ("background", "--background")]:
        if key in case:
            args += [flag, ",".join(map(str, case[key]))]
    return args


@pytest.mark.parametrize("case", CASES)
def test_image_equals_the_command_line_render(cli, vtk_file, mesh, tet_mesh, tmp_path, case):
    exr, stats = tmp_path / "cli.exr", tmp_path / "cli.json"
    subprocess.run([cli, "render", str(vtk_file), "--scalar", "s", "-o", str(exr), "--stats-json", str(stats)]
                   + cli_args(case), check=True, capture_output=True)
    cli_stats = json.loads(stats.read_text())
    # The same file loaded from Python, and the same mesh from arrays.
    from_file = tetcast.render(tetcast.load(vtk_file, scalar="s"), **case)
    from_arrays = tetcast.render(tet_mesh, **case)
    # The hexahedra and their tets as arrays give the same image when the
    # transfer function and unit distance are given (their defaults count cells).
    fixed = dict(case, tf=[(0, 0.1, 0.2, 0.9, 0.1), (255, 0.9, 0.3, 0.1, 0.8)],
                 unit_distance=case.get("unit_distance", 0.7))
    assert np.array_equal(tetcast.render(tet_mesh, **fixed), tetcast.render(mesh, **fixed))
    assert from_file.shape == (case["size"][1], case["size"][0], 4) and from_file.dtype == np.float32
    assert np.array_equal(from_file, from_arrays)
    assert from_file[..., 3].max() > 0.05
    # Bit-equal pixels make bit-equal EXR files through the same writer.
    ours = tmp_path / "python.exr"
    tetcast.save(from_file, ours)
    assert exr_pixels(ours) == exr_pixels(exr)
    assert set(from_file.stats) == set(cli_stats)
    for key in ("width", "height", "active_pixels", "samples", "degenerate_pixels", "lost_pixels", "isa", "lanes"):
        assert from_file.stats[key] == cli_stats[key], key


def test_renders_from_several_threads_at_once_are_identical(mesh):
    views = [(-1, -1, -1), (1, -0.5, 0.2), (0.1, 1, -0.4)]
    serial = [tetcast.render(mesh, view_dir=v, size=(72, 64)) for v in views]
    jobs = [views[k % 3] for k in range(12)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        images = list(pool.map(lambda v: tetcast.render(mesh, view_dir=v, size=(72, 64), threads=1), jobs))
    for k, image in enumerate(images):
        assert np.array_equal(image, serial[k % 3]), k


def test_orbit_turns_about_the_up_axis(mesh):
    frames = list(tetcast.orbit(mesh, frames=4, view_dir=(1, 0, 0), size=32))
    assert len(frames) == 4 and all(isinstance(f, tetcast.Image) for f in frames)
    # A quarter turn about +z takes +x to +y.
    quarter = tetcast.render(mesh, view_dir=(0, 1, 0), up=(0, 0, 1), size=32)
    np.testing.assert_allclose(frames[1], quarter, atol=1e-5)
    assert np.array_equal(frames[0], tetcast.render(mesh, view_dir=(1, 0, 0), up=(0, 0, 1), size=32))
    with pytest.raises(ValueError):
        next(tetcast.orbit(mesh, frames=0))


def test_image_is_an_array_with_stats(mesh):
    image = tetcast.render(mesh, size=(40, 30))
    assert isinstance(image, np.ndarray) and image.shape == (30, 40, 4)
    assert image.stats["width"] == 40 and image.stats["height"] == 30
    # Rays that enter the mesh; those through an edge may still gain nothing.
    covered = int((image[..., 3] > 0).sum())
    assert covered > 0 and covered <= image.stats["active_pixels"] <= covered * 1.05
    # Premultiplied: no colour exceeds its alpha.
    assert np.all(image[..., :3] <= image[..., 3:] + 1e-6)
    assert image[5:10].stats is image.stats


def test_save_and_png(mesh, tmp_path):
    image = tetcast.render(mesh, size=(40, 30))
    png = image._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    tetcast.save(image, tmp_path / "x.png")
    assert (tmp_path / "x.png").read_bytes() == png
    matplotlib_image = pytest.importorskip("matplotlib.image")
    decoded = matplotlib_image.imread(str(tmp_path / "x.png"))
    assert decoded.shape == (30, 40, 4)
    alpha = image[..., 3]
    np.testing.assert_allclose(decoded[..., 3], alpha, atol=1 / 255 + 1e-6)
    with pytest.raises(tetcast.Error):
        tetcast.save(image, tmp_path / "missing-dir" / "x.png")
    with pytest.raises(ValueError):
        tetcast.save(np.zeros((4, 4, 3), np.float32), tmp_path / "y.png")
    with pytest.raises(ValueError, match="width and height"):
        tetcast.png(np.zeros((0, 4, 4), np.float32))
    with pytest.raises(TypeError):
        tetcast.save(np.zeros((4, 4, 4), np.int32), tmp_path / "z.png")


def test_transfer_function_as_points_and_file(mesh, tmp_path):
    points = [(0, 0, 0, 1, 0.5), (128, 0, 1, 0, 2), (255, 1, 0, 0, 4)]
    path = tmp_path / "tf.txt"
    path.write_text("# s r g b a\n" + "\n".join(" ".join(map(str, p)) for p in points) + "\n")
    from_points = tetcast.render(mesh, tf=points, size=48)
    assert np.array_equal(from_points, tetcast.render(mesh, tf=path, size=48))
    assert not np.array_equal(from_points, tetcast.render(mesh, size=48))


def test_prepared_mesh_is_reused(mesh):
    first = tetcast.render(mesh, size=16).stats["prep1_s"]
    assert tetcast.render(mesh, size=16).stats["prep1_s"] == first == mesh.info()["prepare_seconds"]


def test_frame_arrays_are_kept_and_released(box):
    points, hexes, scalar = box
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": scalar})
    assert mesh.frame_bytes_held == 0
    first = tetcast.render(mesh, size=(64, 48))
    held = mesh.frame_bytes_held
    assert held > 0
    # A smaller frame in the kept arrays, then the first again: the same
    # image as a mesh that renders it afresh.
    tetcast.render(mesh, size=(20, 10), view_dir=(1, 0.2, 0.3))
    again = tetcast.render(mesh, size=(64, 48))
    fresh = tetcast.render(tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": scalar}), size=(64, 48))
    assert np.array_equal(np.asarray(again), np.asarray(first))
    assert np.array_equal(np.asarray(again), np.asarray(fresh))
    assert mesh.release_frame()
    assert mesh.frame_bytes_held == 0


def test_perspective_camera_matches_matrices_and_sees_the_mesh():
    mesh = tetcast.demo()
    pos, focal = (4.0, -3.0, 2.5), (0.5, 0.5, 0.5)
    a = tetcast.render(mesh, size=(48, 40), position=pos, focal_point=focal, view_up=(0, 0, 1),
                       view_angle=35, clipping_range=(0.5, 12), isa="scalar")
    assert a.stats["active_pixels"] > 100

    # The same camera as explicit matrices (OpenGL's lookAt and perspective, row-major).
    def look_at(eye, centre, up):
        eye, centre, up = (np.asarray(v, float) for v in (eye, centre, up))
        f = centre - eye
        f /= np.linalg.norm(f)
        s = np.cross(f, up)
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        m = np.identity(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def perspective(fovy, aspect, near, far):
        t = 1 / math.tan(math.radians(fovy) / 2)
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = t / aspect, t
        m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
        m[3, 2] = -1
        return m

    b = tetcast.render(mesh, size=(48, 40), view_matrix=look_at(pos, focal, (0, 0, 1)),
                       projection_matrix=perspective(35, 48 / 40, 0.5, 12), isa="scalar")
    assert np.max(np.abs(np.asarray(a) - np.asarray(b))) < 1e-5


def test_depth_limit_and_output_depth():
    mesh = tetcast.demo()
    kw = dict(size=(32, 32), position=(3, 3, 3), focal_point=(0.5, 0.5, 0.5), isa="scalar")
    open_view = tetcast.render(mesh, depth_opacity=0.2, **kw)
    assert open_view.depth is not None and open_view.depth.shape == (32, 32)
    assert np.all((open_view.depth >= 0) & (open_view.depth <= 1))
    # Opaque geometry right at the near plane hides everything.
    blocked = tetcast.render(mesh, depth_limit=np.zeros((32, 32), np.float32), **kw)
    assert float(np.max(np.asarray(blocked)[..., 3])) == 0.0
    with pytest.raises(ValueError):
        tetcast.render(mesh, depth_limit=np.zeros((3, 3), np.float32), **kw)
    with pytest.raises(ValueError):
        tetcast.render(mesh, focal_point=(0, 0, 0))


def test_blend_modes_give_the_extremes_and_mean_along_the_ray(box):
    """A linear field s = x + 2y + 3z on the box seen along z: every ray
    crosses the whole depth 0.6, so the maximum exceeds the minimum by 1.8
    and the mean by 0.9 in every pixel; red = s / 255 over the range and a
    constant attenuation read the value back as red / opacity."""
    points, hexes, _ = box
    s = points[:, 0] + 2 * points[:, 1] + 3 * points[:, 2]
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": s})
    lo, hi = float(s.min()), float(s.max())
    tf = [(0, 0, 0.5, 0.5, 0.4), (255, 1, 0.5, 0.5, 0.4)]
    shown = {}
    for mode in ("maximum", "minimum", "average"):
        img = np.asarray(tetcast.render(mesh, view_dir=(0, 0, 1), size=(48, 48), zoom=1.3, tf=tf, blend=mode,
                                        isa="scalar"))
        alpha = img[..., 3]
        inside = alpha > 0
        assert np.allclose(alpha[inside], 1 - np.exp(-0.4), atol=1e-6), mode
        shown[mode] = np.where(inside, lo + (hi - lo) * img[..., 0] / np.where(inside, alpha, 1), np.nan)
    inner = np.isfinite(shown["maximum"])
    # Rays grazing the box's sides see only part of the depth: leave the rim out.
    inner[[0, -1], :] = inner[:, [0, -1]] = False
    inner &= np.roll(inner, 1, 0) & np.roll(inner, -1, 0) & np.roll(inner, 1, 1) & np.roll(inner, -1, 1)
    assert inner.sum() > 500
    assert np.allclose((shown["maximum"] - shown["minimum"])[inner], 1.8, atol=1e-4)
    assert np.allclose((shown["average"] - shown["minimum"])[inner], 0.9, atol=1e-4)
    with pytest.raises(ValueError, match="blend"):
        tetcast.render(mesh, size=16, blend="mip")


def test_isosurface_of_a_linear_field_is_its_plane(box):
    """s = x on the box, seen along x: every ray crosses the plane x = 0.5
    once, so the isosurface covers every pixel the box does, with the given
    colour and opacity, and the depth output is that plane's depth (the
    middle of the box's, halfway between its front and back faces)."""
    points, hexes, _ = box
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": points[:, 0].copy()})
    box_alpha = np.asarray(tetcast.render(mesh, view_dir=(1, 0, 0), size=40, tf=[(0, 1, 1, 1, 5), (255, 1, 1, 1, 5)],
                                          isa="scalar"))[..., 3]
    img = tetcast.render(mesh, view_dir=(1, 0, 0), size=40, blend="isosurface", iso=[0.5], iso_colors=(1, 0, 0),
                         iso_opacity=0.75, depth_opacity=0.5, isa="scalar")
    a = np.asarray(img)
    inside = box_alpha > 0
    assert inside.sum() > 200
    assert np.allclose(a[inside][:, 3], 0.75, atol=1e-6) and np.allclose(a[inside][:, 0], 0.75, atol=1e-6)
    assert np.all(a[~inside][:, 3] == 0)
    front = tetcast.render(mesh, view_dir=(1, 0, 0), size=40, blend="isosurface", iso=[0.001], depth_opacity=0.5,
                           isa="scalar").depth
    back = tetcast.render(mesh, view_dir=(1, 0, 0), size=40, blend="isosurface", iso=[0.999], depth_opacity=0.5,
                          isa="scalar").depth
    assert np.allclose(img.depth[inside], 0.5 * (front[inside] + back[inside]), atol=1e-4)
    with pytest.raises(Exception, match="iso"):
        tetcast.render(mesh, size=16, blend="isosurface")


def _blinn_phong(n, view, light, ambient, diffuse, specular, power):
    """The lit white of a surface with normal n seen along view (numpy,
    written out here): two-sided, white light."""
    to_eye = -view / np.linalg.norm(view)
    n = n / np.linalg.norm(n)
    if n @ to_eye < 0:
        n = -n
    to_light = to_eye if light is None else np.asarray(light, float) / np.linalg.norm(light)
    h = to_light + to_eye
    h = h / np.linalg.norm(h)
    return ambient + diffuse * max(n @ to_light, 0.0) + specular * max(n @ h, 0.0) ** power


@pytest.mark.parametrize("normals", ["flat", "smooth"])
def test_shaded_isosurface_of_a_linear_field_is_lit_by_its_gradient(box, normals):
    """s = a.x on the box with its inner points moved at random: every
    tet's gradient is a, which numpy's least squares over all points finds
    again; the white opaque isosurface is then lit, in every pixel, as
    Blinn-Phong says for the normal a (flat and smooth normals alike)."""
    points, hexes, _ = box
    rng = np.random.default_rng(7)
    inner = np.all((points > 1e-9) & (points < points.max(axis=0) - 1e-9), axis=1)
    moved = points.copy()
    moved[inner] += rng.uniform(-0.02, 0.02, size=(inner.sum(), 3))
    a = np.array([0.8, -0.5, 0.3])
    s = moved @ a + 0.1
    gradient = np.linalg.lstsq(np.c_[moved, np.ones(len(moved))], s, rcond=None)[0][:3]
    mesh = tetcast.Mesh(moved, hexes, cell_types=12, point_data={"s": s})
    view = np.array([1.0, 0.4, -0.3])
    light = (0.2, -1.0, 0.5)
    img = np.asarray(tetcast.render(mesh, view_dir=tuple(view), size=48, blend="isosurface", iso=[0.3],
                                    iso_colors=(1, 1, 1), shade=True, ambient=0.1, diffuse=0.6, specular=0.3,
                                    specular_power=12, light_dir=light, normals=normals))
    covered = img[..., 3] > 0.999
    assert covered.sum() > 300
    expected = min(_blinn_phong(gradient, view, light, 0.1, 0.6, 0.3, 12), 1.0)
    assert np.allclose(img[covered][:, 0], expected, atol=1e-5)
    headlight = np.asarray(tetcast.render(mesh, view_dir=tuple(view), size=48, blend="isosurface", iso=[0.3],
                                          iso_colors=(1, 1, 1), shade=True, normals=normals))
    assert np.allclose(headlight[covered][:, 0], _blinn_phong(gradient, view, None, 0, 1, 0, 10), atol=1e-5)


def test_shading_keywords_are_checked(box):
    points, hexes, scalar = box
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": scalar})
    plain = np.asarray(tetcast.render(mesh, size=24))
    assert np.array_equal(plain, np.asarray(tetcast.render(mesh, size=24, shade=False, specular=0.5)))
    shaded = np.asarray(tetcast.render(mesh, size=24, shade=True, normals="smooth",
                                       gradient_opacity=[(0, 1), (5, 0.2)]))
    assert np.abs(shaded - plain).max() > 0.01
    with pytest.raises(ValueError, match="normals"):
        tetcast.render(mesh, size=16, shade=True, normals="phong")
    with pytest.raises(TypeError, match="shade"):
        tetcast.render(mesh, size=16, shade="yes")
    with pytest.raises(Exception, match="specular"):
        tetcast.render(mesh, size=16, shade=True, specular=-1)
    with pytest.raises(ValueError, match="gradient_opacity"):
        tetcast.render(mesh, size=16, gradient_opacity=[(1, 2, 3)])
    with pytest.raises(Exception, match="composite or isosurface"):
        tetcast.render(mesh, size=16, shade=True, blend="maximum")
    with pytest.raises(TypeError, match="positional"):  # the shading keywords are keyword-only
        tetcast.render(mesh, (1, 0, 0), None, 1, 16, None, "exact", None, 0, "auto", None, None, 0.995, None,
                       None, None, None, 30, None, None, None, None, None, None, "composite", None, None, 1.0, True)
