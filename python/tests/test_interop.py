"""Meshes from meshio and VTK objects against the same arrays given directly."""
import numpy as np
import pytest

import tetcast
from conftest import cell_counts

VIEW = dict(view_dir=(-1, -0.7, -0.4), size=(64, 56))


def mixed_cells(box):
    """The box's hexes, the last third of them to be cut into wedges."""
    points, hexes, scalar = box
    third = len(hexes) // 3
    return points, hexes[:-third], hexes[-third:], scalar


def test_from_meshio_equals_the_arrays(box):
    meshio = pytest.importorskip("meshio")
    points, hexes, wedge_hexes, scalar = mixed_cells(box)
    wedges = np.concatenate([wedge_hexes[:, [0, 1, 2, 4, 5, 6]], wedge_hexes[:, [0, 2, 3, 4, 6, 7]]])
    cell_values = [np.arange(len(hexes), dtype=float), 100 + np.arange(len(wedges), dtype=float)]
    m = meshio.Mesh(points, [("hexahedron", hexes), ("wedge", wedges)], point_data={"s": scalar},
                    cell_data={"id": cell_values})
    mesh = tetcast.Mesh.from_meshio(m, scalar="s")
    assert cell_counts(mesh.info()) == {"hexahedron": len(hexes), "wedge": len(wedges)}
    assert mesh.arrays == ["s", "id"]
    flat = np.concatenate([hexes.reshape(-1), wedges.reshape(-1)])
    offsets = np.concatenate([[0], np.cumsum([8] * len(hexes) + [6] * len(wedges))])
    types = [12] * len(hexes) + [13] * len(wedges)
    direct = tetcast.Mesh(points, flat, {"s": scalar}, cell_types=types, offsets=offsets)
    np.testing.assert_array_equal(mesh.tets, direct.tets)
    assert np.array_equal(tetcast.render(mesh, **VIEW), tetcast.render(direct, **VIEW))
    by_cell = tetcast.Mesh.from_meshio(m, scalar="id")
    assert set(np.unique(by_cell.cell_scalars)) == set(np.concatenate(cell_values))


def test_meshio_file_loads_like_from_meshio(box, tmp_path):
    meshio = pytest.importorskip("meshio")
    points, hexes, scalar = box
    tets = tetcast.Mesh(points, hexes, cell_types=12).tets.astype(np.int64)
    m = meshio.Mesh(points, [("tetra", tets)], point_data={"s": scalar})
    meshio.write(str(tmp_path / "t.vtk"), m, file_format="vtk", binary=False)
    loaded = tetcast.load(tmp_path / "t.vtk")
    assert np.array_equal(tetcast.render(loaded, **VIEW), tetcast.render(tetcast.Mesh.from_meshio(m), **VIEW))


def test_from_meshio_rejects_unknown_blocks():
    meshio = pytest.importorskip("meshio")
    m = meshio.Mesh(np.zeros((4, 3)), [("tetra", np.array([[0, 1, 2, 3]]))])
    m.cells[0].type = "sphere"
    with pytest.raises(ValueError, match="sphere"):
        tetcast.Mesh.from_meshio(m)


def vtk_grid(points, hexes, scalar):
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkUnstructuredGrid
    grid = vtkUnstructuredGrid()
    vtk_points = vtkPoints()
    vtk_points.SetData(numpy_to_vtk(points, deep=True))
    grid.SetPoints(vtk_points)
    cells = vtkCellArray()
    offsets = np.arange(len(hexes) + 1, dtype=np.int64) * 8
    cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True),
                  numpy_to_vtkIdTypeArray(hexes.reshape(-1).astype(np.int64), deep=True))
    grid.SetCells(12, cells)
    array = numpy_to_vtk(scalar, deep=True)
    array.SetName("s")
    grid.GetPointData().AddArray(array)
    ids = numpy_to_vtk(np.arange(len(hexes), dtype=np.float32), deep=True)
    ids.SetName("id")
    grid.GetCellData().AddArray(ids)
    return grid


def test_from_vtk_equals_the_arrays(box):
    pytest.importorskip("vtkmodules.vtkCommonDataModel")
    points, hexes, scalar = box
    mesh = tetcast.Mesh.from_vtk(vtk_grid(points, hexes, scalar), scalar="s")
    direct = tetcast.Mesh(points, hexes, {"s": scalar}, cell_types=12)
    assert mesh.arrays == ["s", "id"]
    np.testing.assert_array_equal(mesh.tets, direct.tets)
    assert np.array_equal(tetcast.render(mesh, **VIEW), tetcast.render(direct, **VIEW))


def test_from_vtk_structured_grid(box):
    pytest.importorskip("vtkmodules.vtkCommonDataModel")
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkStructuredGrid
    points, hexes, scalar = box
    grid = vtkStructuredGrid()
    grid.SetDimensions(7, 7, 7)
    vtk_points = vtkPoints()
    vtk_points.SetData(numpy_to_vtk(points, deep=True))
    grid.SetPoints(vtk_points)
    array = numpy_to_vtk(scalar, deep=True)
    array.SetName("s")
    grid.GetPointData().AddArray(array)
    mesh = tetcast.Mesh.from_vtk(grid)
    assert cell_counts(mesh.info()) == {"hexahedron": len(hexes)}
    np.testing.assert_array_equal(mesh.scalars, scalar)
    direct = tetcast.Mesh(points, hexes, {"s": scalar}, cell_types=12)
    assert np.array_equal(tetcast.render(mesh, **VIEW), tetcast.render(direct, **VIEW))
    with pytest.raises(TypeError):
        tetcast.Mesh.from_vtk("not a data set")


CUBE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
CUBE_FACES = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]


def test_polyhedron_from_arrays_and_from_vtk():
    stream = np.concatenate([[len(f)] + f for f in CUBE_FACES])
    scalar = CUBE[:, 0] + 2 * CUBE[:, 2]
    mesh = tetcast.Mesh(CUBE, np.arange(8), {"s": scalar}, cell_types=[42], offsets=[0, 8], faces=stream,
                        face_offsets=[0, len(stream)])
    info = mesh.info()
    assert cell_counts(info) == {"polyhedron": 1}
    assert info["added_points"] == 1 and mesh.n_points == 9
    hexahedron = tetcast.Mesh(CUBE, np.arange(8)[None, :], {"s": scalar}, cell_types=12)
    # The same volume and field however it is cut: the images nearly agree.
    a, b = tetcast.render(mesh, **VIEW), tetcast.render(hexahedron, **VIEW)
    assert a[..., 3].max() > 0.05
    np.testing.assert_allclose(a[..., 3], b[..., 3], atol=0.02)
    with pytest.raises(ValueError, match="go together"):
        tetcast.Mesh(CUBE, np.arange(8), cell_types=[42], offsets=[0, 8], faces=stream)

    pytest.importorskip("vtkmodules.vtkCommonDataModel")
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkIdList, vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkUnstructuredGrid
    grid = vtkUnstructuredGrid()
    points = vtkPoints()
    points.SetData(numpy_to_vtk(CUBE, deep=True))
    grid.SetPoints(points)
    ids = vtkIdList()
    for v in [len(CUBE_FACES)] + stream.tolist():
        ids.InsertNextId(int(v))
    grid.InsertNextCell(42, ids)
    array = numpy_to_vtk(scalar, deep=True)
    array.SetName("s")
    grid.GetPointData().AddArray(array)
    from_vtk = tetcast.Mesh.from_vtk(grid)
    assert cell_counts(from_vtk.info()) == {"polyhedron": 1}
    np.testing.assert_array_equal(from_vtk.tets, mesh.tets)
    assert np.array_equal(tetcast.render(from_vtk, **VIEW), a)
