"""numpy arrays of a VTK data set, for Mesh.from_vtk (imports VTK lazily,
only the modules it needs, so tetcast does not depend on VTK)."""
from typing import Any, Dict

import numpy as np


def _unstructured(dataset: Any) -> Any:
    from vtkmodules.vtkCommonDataModel import vtkDataSet, vtkUnstructuredGrid
    if isinstance(dataset, vtkUnstructuredGrid):
        return dataset
    if not isinstance(dataset, vtkDataSet):
        raise TypeError(f"from_vtk: expected a vtkDataSet, got {type(dataset).__name__}")
    # Structured grids, image data, poly data: the same cells, explicitly.
    from vtkmodules.vtkFiltersCore import vtkAppendFilter
    append = vtkAppendFilter()
    append.AddInputData(dataset)
    append.Update()
    return append.GetOutput()


def _data(attributes: Any) -> Dict[str, np.ndarray]:
    from vtkmodules.util.numpy_support import vtk_to_numpy
    out: Dict[str, np.ndarray] = {}
    for i in range(attributes.GetNumberOfArrays()):
        array = attributes.GetArray(i)  # None for string and other non-numeric arrays
        if array is None or not array.GetName() or array.GetName() in out:
            continue
        out[array.GetName()] = vtk_to_numpy(array)
    return out


def _polyhedra(grid: Any, types: np.ndarray) -> Dict[str, Any]:
    """VTK's per-cell face stream (nfaces, then per face its count and ids)
    as tetcast's (per face: count and ids), with offsets per cell."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    if not np.any(types == 42):
        return {}
    faces = vtk_to_numpy(grid.GetFaces()).astype(np.int64)
    locations = vtk_to_numpy(grid.GetFaceLocations()).astype(np.int64)
    stream = []
    offsets = [0]
    for cell, start in enumerate(locations):
        if types[cell] == 42:
            n_faces, at = int(faces[start]), int(start) + 1
            for _ in range(n_faces):
                count = int(faces[at])
                stream.extend(faces[at:at + count + 1].tolist())
                at += count + 1
        offsets.append(len(stream))
    return {"faces": np.asarray(stream, dtype=np.int64), "face_offsets": np.asarray(offsets, dtype=np.int64)}


def arrays_from_vtk(dataset: Any) -> Dict[str, Any]:
    from vtkmodules.util.numpy_support import vtk_to_numpy
    grid = _unstructured(dataset)
    if grid.GetPoints() is None or grid.GetNumberOfCells() == 0:
        raise ValueError("from_vtk: the data set has no points or no cells")
    cells = grid.GetCells()
    types = vtk_to_numpy(grid.GetCellTypesArray())
    out: Dict[str, Any] = {
        "points": vtk_to_numpy(grid.GetPoints().GetData()),
        "connectivity": vtk_to_numpy(cells.GetConnectivityArray()),
        "offsets": vtk_to_numpy(cells.GetOffsetsArray()),
        "types": types,
        "point_data": _data(grid.GetPointData()),
        "cell_data": _data(grid.GetCellData()),
    }
    out.update(_polyhedra(grid, types))
    return out
