"""Meshes from numpy arrays: every layout and dtype gives the same mesh,
arrays come back out, and bad input raises a clear exception."""
import numpy as np
import pytest

import tetcast
from conftest import box_hexahedra, cell_counts

VIEW = dict(view_dir=(-1, -0.6, -0.3), size=(64, 48))


def test_hexahedra_become_five_or_six_tets_each(box):
    points, hexes, scalar = box
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data={"s": scalar})
    info = mesh.info()
    assert cell_counts(info) == {"hexahedron": len(hexes)}
    assert info["cells"] == len(hexes)
    assert info["format"] == "numpy arrays"
    assert mesh.n_points == len(points)
    assert 5 * len(hexes) <= mesh.n_tets <= 6 * len(hexes)
    assert mesh.arrays == ["s"] and mesh.scalar_name == "s"
    np.testing.assert_array_equal(mesh.points, points)
    np.testing.assert_array_equal(mesh.scalars, scalar)
    assert info["scalar_range"] == pytest.approx((scalar.min(), scalar.max()))


def test_tets_round_trip(box):
    points, hexes, scalar = box
    first = tetcast.Mesh(points, hexes, cell_types=12, point_data=scalar)
    again = tetcast.Mesh(first.points, first.tets, point_data=first.scalars)
    np.testing.assert_array_equal(again.tets, first.tets)
    assert np.array_equal(tetcast.render(first, **VIEW), tetcast.render(again, **VIEW))


def layouts(points, hexes, scalar):
    """The same cells in every layout and dtype the constructor takes."""
    m, k = hexes.shape
    flat = hexes.reshape(-1)
    stream = np.concatenate([np.full((m, 1), k), hexes], axis=1).reshape(-1)
    types = np.full(m, 12, dtype=np.uint8)
    yield "rows int64", dict(points=points, cells=hexes.astype(np.int64), cell_types=12)
    yield "rows int32", dict(points=points, cells=hexes.astype(np.int32), cell_types=types)
    yield "rows uint32", dict(points=points, cells=hexes.astype(np.uint32), cell_types=types)
    yield "rows Fortran order", dict(points=np.asfortranarray(points), cells=np.asfortranarray(hexes),
                                     cell_types=12)
    yield "strided views", dict(points=np.repeat(points, 2, axis=0)[::2], cells=np.repeat(hexes, 2, axis=1)[:, ::2],
                                cell_types=12)
    yield "offsets M+1", dict(points=points, cells=flat, offsets=np.arange(m + 1) * k, cell_types=types)
    yield "offsets M", dict(points=points, cells=flat.astype(np.int32), offsets=np.arange(m) * k, cell_types=types)
    yield "count-prefixed stream", dict(points=points, cells=stream, cell_types=types)
    yield "lists", dict(points=points.tolist(), cells=hexes.tolist(), cell_types=types.tolist())


def test_every_layout_gives_the_same_mesh(box):
    points, hexes, scalar = box
    reference = tetcast.Mesh(points, hexes, cell_types=12, point_data=scalar)
    image = tetcast.render(reference, **VIEW)
    assert image[..., 3].max() > 0.1
    for name, kwargs in layouts(points, hexes, scalar):
        cells = kwargs.pop("cells")
        mesh = tetcast.Mesh(kwargs.pop("points"), cells, point_data=scalar, **kwargs)
        np.testing.assert_array_equal(mesh.tets, reference.tets, err_msg=name)
        assert np.array_equal(tetcast.render(mesh, **VIEW), image), name


def test_float32_points_are_converted_exactly(box):
    points, hexes, scalar = box
    p32 = points.astype(np.float32)
    mesh = tetcast.Mesh(p32, hexes, cell_types=12, point_data=scalar.astype(np.float32))
    np.testing.assert_array_equal(mesh.points, p32.astype(np.float64))
    np.testing.assert_array_equal(mesh.scalars, scalar.astype(np.float32).astype(np.float64))


def test_points_are_copied_and_outputs_are_read_only_views(box):
    points, hexes, scalar = box
    points = points.copy()
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data=scalar)
    before = tetcast.render(mesh, **VIEW)
    points[:] = 0  # the mesh holds its own copy
    assert np.array_equal(tetcast.render(mesh, **VIEW), before)
    tets = mesh.tets
    assert tets.dtype == np.uint32 and tets.shape == (mesh.n_tets, 4)
    assert not tets.flags.writeable and not mesh.scalars.flags.writeable
    # Views of the prepared mesh, not copies: two calls share memory.
    assert np.shares_memory(tets, mesh.tets) and np.shares_memory(mesh.scalars, mesh.scalars)
    assert not np.shares_memory(mesh.points, mesh.points)
    with pytest.raises(ValueError):
        tets[0, 0] = 1
    # The view keeps the mesh alive.
    del mesh
    assert int(tets.max()) < len(points)


def test_mixed_cells_and_cell_data():
    points, hexes, _ = box_hexahedra(n=3)
    # Half the hexes as hexes, the other half as wedges (two per hex).
    m = len(hexes)
    keep, split = hexes[: m // 2], hexes[m // 2:]
    wedges = np.concatenate([split[:, [0, 1, 2, 4, 5, 6]], split[:, [0, 2, 3, 4, 6, 7]]])
    cells = np.concatenate([keep.reshape(-1), wedges.reshape(-1)])
    counts = np.concatenate([np.full(len(keep), 8), np.full(len(wedges), 6)])
    offsets = np.concatenate([[0], np.cumsum(counts)])
    types = np.concatenate([np.full(len(keep), 12), np.full(len(wedges), 13)])
    values = np.arange(len(types), dtype=np.float64)
    mesh = tetcast.Mesh(points, cells, cell_types=types, cell_data={"id": values}, offsets=offsets)
    info = mesh.info()
    assert cell_counts(info) == {"hexahedron": len(keep), "wedge": len(wedges)}
    assert info["scalar"]["association"] == "cell" and info["scalar"]["name"] == "id"
    assert set(np.unique(mesh.cell_scalars)) == set(values)
    assert tetcast.render(mesh, **VIEW)[..., 3].max() > 0


def test_vector_component_selection(box):
    points, hexes, scalar = box
    vectors = np.stack([scalar, 2 * scalar, points[:, 0]], axis=1)
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data={"v": vectors}, scalar="v:y")
    np.testing.assert_allclose(mesh.scalars, 2 * scalar)
    magnitude = tetcast.Mesh(points, hexes, cell_types=12, point_data={"v": vectors})
    np.testing.assert_allclose(magnitude.scalars, np.linalg.norm(vectors, axis=1))


TET_POINTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
TET = np.array([[0, 1, 2, 3]])


@pytest.mark.parametrize("points, cells, kwargs, error, text", [
    (TET_POINTS[:, :2], TET, {}, ValueError, "shape (N, 3)"),
    (TET_POINTS.astype(np.int64), TET, {}, TypeError, "float32 or float64"),
    (TET_POINTS, TET.astype(np.float64), {}, TypeError, "integers"),
    (TET_POINTS, [[0, 1, 2, 4]], {}, ValueError, "cells[0, 3] = 4 is out of range"),
    (TET_POINTS, [[0, 1, -1, 2]], {}, ValueError, "cells[0, 2] = -1 is out of range"),
    (np.where(np.eye(4, 3) == 1, np.nan, TET_POINTS), TET, {}, ValueError, "points[0] is not finite"),
    (TET_POINTS, [[0, 1, 2, 3, 0]], {}, ValueError, "give cell_types"),
    (TET_POINTS, [0, 1, 2, 3], {}, ValueError, "needs cell_types"),
    (TET_POINTS, [4, 0, 1, 2], {"cell_types": [10]}, ValueError, "more entries than the stream has left"),
    (TET_POINTS, [0, 1, 2, 3], {"cell_types": [10], "offsets": [0, 5]}, ValueError, "out of range"),
    (TET_POINTS, [0, 1, 2, 3], {"cell_types": [10, 10], "offsets": [0, 3, 2]}, ValueError, "smaller than"),
    (TET_POINTS, TET, {"cell_types": [10, 10]}, ValueError, "one per cell"),
    (TET_POINTS, TET, {"cell_types": [99]}, ValueError, "not a VTK cell type"),
    (TET_POINTS, TET, {"point_data": {"s": np.zeros(3)}}, ValueError, "has 3 values, the mesh has 4 points"),
    (TET_POINTS, TET, {"point_data": {"s": np.array(["a"] * 4)}}, TypeError, "array of numbers"),
    (TET_POINTS, TET, {"cell_data": [1.0]}, TypeError, "dict"),
    (TET_POINTS, TET, {"cell_data_mode": "nearest"}, ValueError, "'exact' or 'average'"),
    (TET_POINTS, np.zeros((1, 2, 4), dtype=int), {}, ValueError, "got shape (1, 2, 4)"),
])
def test_bad_arrays_raise_clear_errors(points, cells, kwargs, error, text):
    with pytest.raises(error) as caught:
        tetcast.Mesh(points, cells, **kwargs)
    assert text in str(caught.value)


def test_library_errors_are_tetcast_errors():
    assert issubclass(tetcast.Error, RuntimeError)
    with pytest.raises(tetcast.Error, match="nope"):
        tetcast.Mesh(TET_POINTS, TET, point_data={"s": np.arange(4.0)}, scalar="nope")
    with pytest.raises(tetcast.Error, match=r"point 1: the scalar \(s\) is NaN"):
        tetcast.Mesh(TET_POINTS, TET, point_data={"s": np.array([0, np.nan, 1, 2])})
    # Wrong point count for the cell type, found by the library.
    with pytest.raises(tetcast.Error):
        tetcast.Mesh(TET_POINTS, [[0, 1, 2, 3]], cell_types=[12])
    with pytest.raises(tetcast.Error, match="no-such-file"):
        tetcast.load("/nonexistent/no-such-file.vtu")


def test_bad_render_arguments_raise(box):
    points, hexes, scalar = box
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data=scalar)
    for kwargs, error in [
        (dict(size=0), ValueError), (dict(size=(10,)), TypeError), (dict(size="big"), ValueError),
        (dict(view_dir=(0, 0)), ValueError), (dict(view_dir=(0, 0, float("nan"))), ValueError),
        (dict(zoom=0), ValueError), (dict(zoom=-1), ValueError), (dict(unit_distance=0), ValueError),
        (dict(integrator="best"), ValueError), (dict(isa="mmx"), ValueError),
        (dict(scalar_range=(1, 0)), ValueError), (dict(background=(0, 0, 0)), ValueError),
        (dict(threads=-1), ValueError), (dict(max_alpha=2), ValueError),
        (dict(tf=[(0, 1, 1, 1)]), ValueError), (dict(tf=[("a", 1, 1, 1, 1)] * 2), TypeError),
        (dict(tf=[(0, 0, 0, 0, 1)]), tetcast.Error), (dict(tf=[(10, 0, 0, 0, 1), (5, 0, 0, 0, 1)]), tetcast.Error),
        (dict(tf="/nonexistent/tf.txt"), tetcast.Error),
    ]:
        with pytest.raises(error):
            tetcast.render(mesh, **kwargs)
    with pytest.raises(TypeError):
        tetcast.render(points)


def test_tets_taken_directly_equal_the_tetrahedralisation_stage(box):
    """(M, 4) tets with a point array skip the split; given with explicit
    cell types they go through it. Both must be the same mesh."""
    points, hexes, scalar = box
    tets = tetcast.Mesh(points, hexes, cell_types=12).tets.astype(np.int64)
    vectors = np.stack([scalar, -scalar, scalar], axis=1)
    data = {"s": scalar, "v": vectors}
    direct = tetcast.Mesh(points, tets, point_data=data)
    staged = tetcast.Mesh(points, tets, cell_types=10, point_data=data)
    np.testing.assert_array_equal(direct.tets, staged.tets)
    np.testing.assert_array_equal(direct.scalars, staged.scalars)
    assert np.array_equal(tetcast.render(direct, **VIEW), tetcast.render(staged, **VIEW))
    a, b = direct.info(), staged.info()
    assert a.pop("mean_cell_size") == pytest.approx(b.pop("mean_cell_size"), rel=1e-9)
    # Both keep each tet's source cell (4 bytes a tet), for values given later.
    assert b.pop("memory_bytes") == a.pop("memory_bytes")
    for key in ("build_seconds", "prepare_seconds", "bytes_per_tet", "render_bytes_per_tet"):
        a.pop(key), b.pop(key)
    assert a == b


def test_random_bad_input_raises_and_never_crashes():
    """Random shapes, dtypes and values: every call either makes a mesh
    or raises one of the documented exceptions."""
    rng = np.random.default_rng(8)
    dtypes = [np.float64, np.float32, np.int32, np.int64, np.uint8, np.int8, np.float16, bool]
    outcomes = {"mesh": 0, "error": 0}
    for _ in range(300):
        n = int(rng.integers(0, 12))
        points = rng.normal(size=(n, int(rng.choice([3] * 8 + [2, 4])))).astype(rng.choice(dtypes[:2] * 4 + [np.int64]))
        if rng.random() < 0.1 and points.size:
            points.flat[rng.integers(points.size)] = np.nan if points.dtype.kind == "f" else 0
        m = int(rng.integers(0, 5))
        layout = rng.integers(0, 3)
        kwargs = {}
        lo, hi = (0, max(n, 1)) if rng.random() < 0.7 else (-2, n + 2)
        if layout == 0:
            cells = rng.integers(lo, hi, size=(m, int(rng.choice([4, 4, 8, 6, 5])))).astype(rng.choice(dtypes))
            if cells.shape[1] != 4 or rng.random() < 0.3:
                kwargs["cell_types"] = rng.choice([10, 12, 13, 14, 99, 42, 0])
        elif layout == 1:
            cells = rng.integers(lo, hi, size=int(rng.integers(0, 20)))
            kwargs["offsets"] = np.sort(rng.integers(-1, cells.size + 2, size=m + 1))
            kwargs["cell_types"] = rng.choice([10, 12, 42], size=m)
        else:
            cells = rng.integers(-1, 9, size=int(rng.integers(0, 20)))
            kwargs["cell_types"] = rng.choice([10, 14, 12], size=int(rng.integers(0, 4)))
        if rng.random() < 0.3:
            kwargs["point_data"] = {"s": rng.normal(size=int(rng.choice([n, n + 1])))}
        if rng.random() < 0.2:
            kwargs["cell_data"] = {"c": rng.normal(size=int(rng.choice([m, 1])))}
        try:
            mesh = tetcast.Mesh(points, cells, **kwargs)
            tetcast.render(mesh, size=8)
            outcomes["mesh"] += 1
        except (ValueError, TypeError, tetcast.Error):
            outcomes["error"] += 1
    assert outcomes["error"] > 100 and outcomes["mesh"] > 0
