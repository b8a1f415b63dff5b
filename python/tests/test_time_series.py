"""Scalars replaced and time steps shown on a prepared mesh, against meshes
prepared afresh with the same values; series written with meshio."""
import numpy as np
import pytest

import tetcast
from conftest import box_hexahedra

VIEW = dict(size=(48, 40), view_dir=(-1, -0.5, -0.3), threads=2)


def test_set_scalars_equals_a_mesh_made_with_them():
    points, hexes, scalar = box_hexahedra(5)
    mesh = tetcast.Mesh(points, hexes, cell_types=12, point_data=scalar)
    other = np.cos(4 * points[:, 0]) + points[:, 1] * points[:, 2]
    before = mesh.scalars.copy()
    mesh.set_scalars(other)
    fresh = tetcast.Mesh(points, hexes, cell_types=12, point_data=other)
    rng = (float(other.min()), float(other.max()))
    assert np.array_equal(tetcast.render(mesh, scalar_range=rng, **VIEW),
                          tetcast.render(fresh, scalar_range=rng, **VIEW))
    assert not np.array_equal(before, mesh.scalars)
    cells = np.sin(np.arange(len(hexes)) * 0.7)
    mesh.set_scalars(cells, association="cell")
    fresh_cells = tetcast.Mesh(points, hexes, cell_types=12, cell_data={"c": cells})
    rng = (float(cells.min()), float(cells.max()))
    assert np.array_equal(tetcast.render(mesh, scalar_range=rng, **VIEW),
                          tetcast.render(fresh_cells, scalar_range=rng, **VIEW))
    with pytest.raises(tetcast.Error):
        mesh.set_scalars(other[:-1])
    with pytest.raises(ValueError):
        mesh.set_scalars(other, association="edge")
    assert mesh.time_steps == []


@pytest.fixture
def series(tmp_path):
    meshio = pytest.importorskip("meshio")
    points, hexes, _ = box_hexahedra(4)
    files = []
    for k in range(3):
        f = np.sin(3 * points[:, 0] + k) * points[:, 2] + 0.5 * k
        path = tmp_path / ("run_%04d.vtu" % k)
        meshio.write(str(path), meshio.Mesh(points, [("hexahedron", hexes)], point_data={"f": f}))
        files.append(path)
    pvd = tmp_path / "run.pvd"
    pvd.write_text('<VTKFile type="Collection" version="0.1">\n<Collection>\n' +
                   "".join('<DataSet timestep="%g" part="0" file="%s"/>\n' % (0.5 * k, f.name)
                           for k, f in enumerate(files)) + "</Collection>\n</VTKFile>\n")
    return files, pvd


def test_time_steps_of_a_file_series_and_a_pvd(series):
    files, pvd = series
    mesh = tetcast.load(files[0])
    assert mesh.time_steps == [0.0, 1.0, 2.0]
    assert mesh.time_step == 0
    mesh.set_time_step(2)
    assert mesh.time_step == 2
    rng = (-2.0, 3.0)
    expected = tetcast.render(tetcast.load(files[2]), scalar_range=rng, **VIEW)
    assert np.array_equal(tetcast.render(mesh, scalar_range=rng, **VIEW), expected)
    collection = tetcast.load(pvd, time_step=0)
    assert collection.time_steps == [0.0, 0.5, 1.0]
    collection.set_time_step(2)
    assert np.array_equal(tetcast.render(collection, scalar_range=rng, **VIEW), expected)
    assert np.array_equal(tetcast.render(tetcast.load(pvd, time_step=2), scalar_range=rng, **VIEW), expected)
    with pytest.raises(IndexError):
        mesh.set_time_step(3)


def test_animate_uses_one_range_over_the_steps(series):
    files, _ = series
    mesh = tetcast.load(files[1])
    frames = list(tetcast.animate(mesh, **VIEW))
    assert len(frames) == 3
    values = [tetcast.load(f).scalars for f in files]
    rng = (float(min(v.min() for v in values)), float(max(v.max() for v in values)))
    for k, frame in enumerate(frames):
        assert np.array_equal(frame, tetcast.render(tetcast.load(files[k]), scalar_range=rng, **VIEW)), k
    assert len(list(tetcast.animate(mesh, steps=[2, 0], range_per_step=True, **VIEW))) == 2
