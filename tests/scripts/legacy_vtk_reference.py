"""Writes legacy VTK files with VTK's own writers and describes them as VTK
reads them back, for tests/test_legacy_vtk_reader.cpp.

usage: python3 legacy_vtk_reference.py OUTDIR
       python3 legacy_vtk_reference.py --summary FILE OUT.json
Writes OUTDIR/<case>_<ascii|binary>_<42|51>.vtk and OUTDIR/reference.json:
per file its points, cells (types, point ids, polyhedron face streams),
structured dimensions, arrays (name, components, values), the active point
scalars and the total volume of its 3D cells.
"""
import json
import math
import os
import sys
import warnings

from vtkmodules.vtkCommonCore import (vtkDoubleArray, vtkFloatArray, vtkIdList, vtkIntArray, vtkLogger,
                                      vtkPoints, vtkStringArray, vtkUnsignedCharArray)
from vtkmodules.vtkCommonDataModel import (vtkGenericCell, vtkImageData, vtkRectilinearGrid, vtkStructuredGrid,
                                           vtkUnstructuredGrid)
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter
from vtkmodules.vtkIOLegacy import (vtkDataSetReader, vtkRectilinearGridWriter, vtkStructuredGridWriter,
                                    vtkStructuredPointsWriter, vtkUnstructuredGridWriter)

# Every linear 3D cell type, quadratic ones, and a triangle (skipped by the split).
CELL_TYPES = [10, 11, 12, 13, 14, 15, 16, 24, 25, 26, 27, 29, 5]
POLYHEDRON = 42


def reference_cell_points(cell_type):
    cell = vtkGenericCell()
    cell.SetCellType(cell_type)
    pcoords = cell.GetParametricCoords()
    points = [tuple(pcoords[3 * i + a] for a in range(3)) for i in range(cell.GetNumberOfPoints())]
    if cell_type == 27:
        # VTK's parametric mid-edge points of the apex edges are not on those
        # edges; put them there, so that the cell is straight-edged.
        for node, (a, b) in enumerate([(0, 1), (1, 2), (2, 3), (3, 0), (0, 4), (1, 4), (2, 4), (3, 4)], start=5):
            points[node] = tuple((points[a][i] + points[b][i]) / 2 for i in range(3))
    return points


def add_arrays(data, count, prefix, scale):
    """Point or cell data: an active SCALARS, VECTORS, and FIELD arrays."""
    scalars = vtkFloatArray()
    scalars.SetName(prefix + "pressure")
    vectors = vtkDoubleArray()
    vectors.SetName(prefix + "velocity")
    vectors.SetNumberOfComponents(3)
    pair = vtkDoubleArray()
    pair.SetName(prefix + "pair")
    pair.SetNumberOfComponents(2)
    quad = vtkFloatArray()
    quad.SetName(prefix + "four")
    quad.SetNumberOfComponents(4)
    ids = vtkIntArray()
    ids.SetName(prefix + "ids")
    names = vtkStringArray()
    names.SetName(prefix + "names")
    for i in range(count):
        scalars.InsertNextValue(scale * math.sin(0.3 * i) + 2)
        vectors.InsertNextTuple3(i * 0.5, -i / 3.0, 1.0 / (i + 1))
        pair.InsertNextTuple2(i * 1e-3, i * 1e3 + 0.1)
        quad.InsertNextTuple4(i, i + 0.25, -i, 7)
        ids.InsertNextValue(1000 - 3 * i)
        names.InsertNextValue("n%d" % i)
    data.SetScalars(scalars)
    data.SetVectors(vectors)
    for a in (pair, quad, ids, names):
        data.AddArray(a)


def add_point_attributes(data, count):
    """NORMALS, TENSORS and TEXTURE_COORDINATES."""
    normals = vtkFloatArray()
    normals.SetName("normals")
    normals.SetNumberOfComponents(3)
    tensors = vtkDoubleArray()
    tensors.SetName("stress")
    tensors.SetNumberOfComponents(9)
    tcoords = vtkFloatArray()
    tcoords.SetName("uv")
    tcoords.SetNumberOfComponents(2)
    for i in range(count):
        normals.InsertNextTuple3(0, 0, 1 if i % 2 else -1)
        tensors.InsertNextTuple9(*[i + 0.1 * c for c in range(9)])
        tcoords.InsertNextTuple2(i / 10.0, 1 - i / 10.0)
    data.SetNormals(normals)
    data.SetTensors(tensors)
    data.SetTCoords(tcoords)


def unstructured():
    grid = vtkUnstructuredGrid()
    points = vtkPoints()
    points.SetDataTypeToFloat()
    grid.SetPoints(points)
    for n, cell_type in enumerate(CELL_TYPES):
        first = points.GetNumberOfPoints()
        for (r, s, t) in reference_cell_points(cell_type):
            points.InsertNextPoint(3 * n + r + 0.1 * s, s, t + 0.05 * r)
        ids = vtkIdList()
        for i in range(points.GetNumberOfPoints() - first):
            ids.InsertNextId(first + i)
        grid.InsertNextCell(cell_type, ids)
    # A polyhedron: a cube cut by a slanted top (6 faces, 8 points).
    first = points.GetNumberOfPoints()
    x0 = 3 * len(CELL_TYPES)
    for (x, y, z) in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1.5), (1, 1, 1.5), (0, 1, 1)]:
        points.InsertNextPoint(x0 + x, y, z)
    faces = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    stream = vtkIdList()
    stream.InsertNextId(len(faces))
    for f in faces:
        stream.InsertNextId(len(f))
        for i in f:
            stream.InsertNextId(first + i)
    grid.InsertNextCell(POLYHEDRON, stream)
    add_arrays(grid.GetPointData(), grid.GetNumberOfPoints(), "", 1.0)
    add_point_attributes(grid.GetPointData(), grid.GetNumberOfPoints())
    add_arrays(grid.GetCellData(), grid.GetNumberOfCells(), "cell_", 10.0)
    return grid, vtkUnstructuredGridWriter


def structured():
    grid = vtkStructuredGrid()
    dims = (4, 3, 2)
    grid.SetDimensions(*dims)
    points = vtkPoints()
    for k in range(dims[2]):
        for j in range(dims[1]):
            for i in range(dims[0]):
                points.InsertNextPoint(i + 0.1 * j * j, j + 0.05 * i, k * (1 + 0.1 * i))
    grid.SetPoints(points)
    add_arrays(grid.GetPointData(), grid.GetNumberOfPoints(), "", 1.0)
    add_arrays(grid.GetCellData(), grid.GetNumberOfCells(), "cell_", 10.0)
    return grid, vtkStructuredGridWriter


def rectilinear():
    grid = vtkRectilinearGrid()
    coordinates = ([0, 0.5, 2], [-1, 0, 1, 3], [0, 0.25, 0.75])
    grid.SetDimensions(*(len(c) for c in coordinates))
    arrays = []
    for c in coordinates:
        a = vtkDoubleArray()
        for v in c:
            a.InsertNextValue(v)
        arrays.append(a)
    grid.SetXCoordinates(arrays[0])
    grid.SetYCoordinates(arrays[1])
    grid.SetZCoordinates(arrays[2])
    add_arrays(grid.GetPointData(), grid.GetNumberOfPoints(), "", 1.0)
    add_arrays(grid.GetCellData(), grid.GetNumberOfCells(), "cell_", 10.0)
    return grid, vtkRectilinearGridWriter


def structured_points():
    image = vtkImageData()
    image.SetDimensions(3, 4, 5)
    image.SetOrigin(-1, 2, 0.5)
    image.SetSpacing(0.5, 0.25, 2)
    colours = vtkUnsignedCharArray()
    colours.SetName("colour")
    colours.SetNumberOfComponents(3)
    density = vtkFloatArray()
    density.SetName("density")
    for i in range(image.GetNumberOfPoints()):
        colours.InsertNextTuple3(i % 256, (7 * i) % 256, 255 - i % 256)
        density.InsertNextValue(i * 0.5)
    image.GetPointData().SetScalars(colours)
    image.GetPointData().AddArray(density)
    add_arrays(image.GetCellData(), image.GetNumberOfCells(), "cell_", 10.0)
    return image, vtkStructuredPointsWriter


def describe_arrays(data):
    out = []
    for a in range(data.GetNumberOfArrays()):
        array = data.GetAbstractArray(a)
        if not array.IsNumeric():
            continue
        values = [array.GetComponent(t, c) for t in range(array.GetNumberOfTuples())
                  for c in range(array.GetNumberOfComponents())]
        out.append({"name": array.GetName(), "components": array.GetNumberOfComponents(), "values": values})
    return out


def total_volume(data):
    """The volume of the tets VTK splits the cells into (vtkCellSizeFilter
    alone measures some quadratic cells wrongly)."""
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(data)
    tets.TetrahedraOnlyOn()
    sizes = vtkCellSizeFilter()
    sizes.SetInputConnection(tets.GetOutputPort())
    sizes.ComputeVertexCountOff()
    sizes.ComputeLengthOff()
    sizes.ComputeAreaOff()
    sizes.ComputeVolumeOn()
    sizes.Update()
    volumes = sizes.GetOutput().GetCellData().GetArray("Volume")
    return sum(abs(volumes.GetValue(c)) for c in range(volumes.GetNumberOfTuples()))


def describe(path):
    data = read(path)
    n = data.GetNumberOfPoints()
    d = {
        "points": [list(data.GetPoint(i)) for i in range(n)],
        "point_data": describe_arrays(data.GetPointData()),
        "cell_data": describe_arrays(data.GetCellData()),
        "cell_count": data.GetNumberOfCells(),
        "volume": total_volume(data),
    }
    scalars = data.GetPointData().GetScalars()
    d["active_scalars"] = scalars.GetName() if scalars else ""
    if data.IsA("vtkUnstructuredGrid"):
        cells = []
        for c in range(data.GetNumberOfCells()):
            ids = vtkIdList()
            data.GetCellPoints(c, ids)
            cell = {"type": data.GetCellType(c), "points": [ids.GetId(i) for i in range(ids.GetNumberOfIds())]}
            if data.GetCellType(c) == POLYHEDRON:
                faces = vtkIdList()
                data.GetFaceStream(c, faces)
                cell["faces"] = [faces.GetId(i) for i in range(1, faces.GetNumberOfIds())]
            cells.append(cell)
        d["cells"] = cells
    else:
        with warnings.catch_warnings():  # the call is deprecated in newer VTK, its replacement missing in older
            warnings.simplefilter("ignore", DeprecationWarning)
            d["dims"] = list(data.GetDimensions())
    return d


def read(path):
    reader = vtkDataSetReader()
    reader.SetFileName(path)
    reader.ReadAllScalarsOn()
    reader.ReadAllVectorsOn()
    reader.ReadAllNormalsOn()
    reader.ReadAllTensorsOn()
    reader.ReadAllTCoordsOn()
    reader.ReadAllColorScalarsOn()
    reader.ReadAllFieldsOn()
    reader.Update()
    return reader.GetOutput()


def summarise_arrays(data):
    out = []
    for a in range(data.GetNumberOfArrays()):
        array = data.GetAbstractArray(a)
        if array.IsNumeric():
            out.append({"name": array.GetName(), "components": array.GetNumberOfComponents(),
                        "tuples": array.GetNumberOfTuples(),
                        "ranges": [list(array.GetRange(c)) for c in range(array.GetNumberOfComponents())],
                        "magnitude": list(array.GetRange(-1)), "first": array.GetTuple(0)})
    return out


def summary(path, out):
    """Counts, cell types and array ranges of a (large) file."""
    data = read(path)
    types = {}
    if data.IsA("vtkUnstructuredGrid"):
        for c in range(data.GetNumberOfCells()):
            types[str(data.GetCellType(c))] = types.get(str(data.GetCellType(c)), 0) + 1
    d = {"points": data.GetNumberOfPoints(), "cells": data.GetNumberOfCells(), "types": types,
         "point_data": summarise_arrays(data.GetPointData()), "cell_data": summarise_arrays(data.GetCellData()),
         "first_point": list(data.GetPoint(0)), "last_point": list(data.GetPoint(data.GetNumberOfPoints() - 1)),
         "bounds": list(data.GetBounds())}
    with open(out, "w") as f:
        json.dump(d, f)


def main():
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)  # the volume filter warns about the triangle
    if sys.argv[1] == "--summary":
        return summary(sys.argv[2], sys.argv[3])
    out = sys.argv[1]
    reference = {}
    for case, make in [("unstructured", unstructured), ("structured", structured),
                       ("rectilinear", rectilinear), ("points", structured_points)]:
        data, writer_class = make()
        for encoding in ("ascii", "binary"):
            for version in (42, 51):
                name = "%s_%s_%d.vtk" % (case, encoding, version)
                path = os.path.join(out, name)
                writer = writer_class()
                writer.SetInputData(data)
                writer.SetFileName(path)
                if version == 42:
                    writer.SetFileVersion(42)
                if encoding == "binary":
                    writer.SetFileTypeToBinary()
                writer.Write()
                reference[name] = describe(path)
    with open(os.path.join(out, "reference.json"), "w") as f:
        json.dump(reference, f)


main()
