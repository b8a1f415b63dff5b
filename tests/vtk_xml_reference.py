"""Writes the VTK XML files the reader tests read, with VTK's own writers,
and what VTK has in memory for each (reference.json), so the tests compare
tetcast's reading with VTK's writing.

usage: python3 vtk_xml_reference.py OUTDIR SPX_VTK
"""
import json
import math
import os
import sys

from vtkmodules.vtkCommonCore import (vtkDoubleArray, vtkFloatArray, vtkIdList, vtkIntArray, vtkPoints,
                                      vtkShortArray, vtkStringArray, vtkUnsignedCharArray)
from vtkmodules.vtkCommonDataModel import (VTK_HEXAHEDRON, VTK_POLYHEDRON, VTK_PYRAMID, VTK_TETRA, VTK_WEDGE,
                                           vtkImageData, vtkRectilinearGrid, vtkStructuredGrid, vtkUnstructuredGrid)
from vtkmodules.vtkCommonMath import vtkMatrix3x3
from vtkmodules.vtkFiltersGeneral import vtkImageDataToPointSet
from vtkmodules.vtkFiltersParallel import vtkExtractUnstructuredGridPiece
from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader
from vtkmodules.vtkIOParallelXML import vtkXMLPImageDataWriter, vtkXMLPStructuredGridWriter, vtkXMLPUnstructuredGridWriter
from vtkmodules.vtkIOXML import (vtkXMLImageDataWriter, vtkXMLRectilinearGridWriter, vtkXMLStructuredGridWriter,
                                 vtkXMLUnstructuredGridWriter)

out = sys.argv[1]
spx_path = sys.argv[2]
reference = {"meshes": {}, "files": []}


def arrays(data, skip=()):
    result = []
    for i in range(data.GetNumberOfArrays()):
        a = data.GetArray(i)
        if a is None or a.GetName() in skip:
            continue  # string arrays have no numeric view
        nc = a.GetNumberOfComponents()
        values = [a.GetComponent(t, c) for t in range(a.GetNumberOfTuples()) for c in range(nc)]
        result.append({"name": a.GetName(), "components": nc, "values": values})
    return result


def describe(ds, structured_dims=None):
    n = ds.GetNumberOfPoints()
    pts = [c for i in range(n) for c in ds.GetPoint(i)]
    d = {"points": pts, "point_data": arrays(ds.GetPointData()), "cell_data": arrays(ds.GetCellData())}
    scalars = ds.GetPointData().GetScalars() or ds.GetCellData().GetScalars()
    d["active_scalars"] = scalars.GetName() if scalars else ""
    if structured_dims:
        d["dims"] = list(structured_dims)
        return d
    types, offsets, conn, faces = [], [0], [], []
    ids = vtkIdList()
    for c in range(ds.GetNumberOfCells()):
        types.append(ds.GetCellType(c))
        ds.GetCellPoints(c, ids)
        conn += [ids.GetId(k) for k in range(ids.GetNumberOfIds())]
        offsets.append(len(conn))
        if ds.GetCellType(c) == VTK_POLYHEDRON:
            ds.GetFaceStream(c, ids)
            stream = [ids.GetId(k) for k in range(ids.GetNumberOfIds())]
            faces.append(stream[1:])  # without the face count, as CellMesh keeps it
        else:
            faces.append([])
    d.update(types=types, offsets=offsets, connectivity=conn, faces=faces)
    return d


def mixed_mesh():
    """A hexahedron with a wedge on top, a pyramid and a tetrahedron beside
    it, and a cube-shaped polyhedron: every kind the split handles."""
    ug = vtkUnstructuredGrid()
    p = vtkPoints()
    coords = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1),
              (0.5, 0, 1.7), (0.5, 1, 1.7),        # wedge ridge: 8, 9
              (2, 0.5, 0.5),                        # pyramid apex: 10
              (1.5, -1, 0.25),                      # tet: 11
              (3, 0, 0), (4, 0, 0), (4, 1, 0), (3, 1, 0), (3, 0, 1), (4, 0, 1), (4, 1, 1), (3, 1, 1)]
    for c in coords:
        p.InsertNextPoint(*[v + 0.125 * math.sin(3 * i + 1) * 0.01 for i, v in enumerate(c)])
    ug.SetPoints(p)
    ug.InsertNextCell(VTK_HEXAHEDRON, 8, [0, 1, 2, 3, 4, 5, 6, 7])
    ug.InsertNextCell(VTK_WEDGE, 6, [4, 5, 8, 7, 6, 9])
    ug.InsertNextCell(VTK_PYRAMID, 5, [1, 2, 6, 5, 10])
    ug.InsertNextCell(VTK_TETRA, 4, [1, 5, 10, 11])
    faces = [4, 12, 15, 14, 13, 4, 16, 17, 18, 19, 4, 12, 13, 17, 16,
             4, 13, 14, 18, 17, 4, 14, 15, 19, 18, 4, 15, 12, 16, 19]
    stream = vtkIdList()  # a polyhedron is given by its face stream: nfaces, then (npts, ids) per face
    for v in [6] + faces:
        stream.InsertNextId(v)
    ug.InsertNextCell(VTK_POLYHEDRON, stream)
    n = ug.GetNumberOfPoints()
    temp = vtkDoubleArray(); temp.SetName("temperature")
    vel = vtkFloatArray(); vel.SetName("velocity"); vel.SetNumberOfComponents(3)
    tag = vtkUnsignedCharArray(); tag.SetName("tag")
    label = vtkStringArray(); label.SetName("label")
    for i in range(n):
        x, y, z = ug.GetPoint(i)
        temp.InsertNextValue(1.0 / 3.0 + x * x - 2 * y + 0.1 * z + i * 1e-7)
        vel.InsertNextTuple3(x + 0.5, -y, z * z)
        tag.InsertNextValue(i % 7)
        label.InsertNextValue("p%d" % i)
    ug.GetPointData().AddArray(temp)
    ug.GetPointData().AddArray(vel)
    ug.GetPointData().AddArray(tag)
    ug.GetPointData().AddArray(label)
    ug.GetPointData().SetActiveScalars("temperature")
    mat = vtkShortArray(); mat.SetName("material")
    for c in range(ug.GetNumberOfCells()):
        mat.InsertNextValue(-3 + 2 * c)
    ug.GetCellData().AddArray(mat)
    return ug


def configure(w, mode, comp, header, ids, order, block=None):
    if mode == "ascii":
        w.SetDataModeToAscii()
    elif mode == "binary":
        w.SetDataModeToBinary()
    else:
        w.SetDataModeToAppended()
        w.SetEncodeAppendedData(1 if mode == "appended64" else 0)
    {"none": w.SetCompressorTypeToNone, "zlib": w.SetCompressorTypeToZLib,
     "lz4": w.SetCompressorTypeToLZ4, "lzma": w.SetCompressorTypeToLZMA}[comp]()
    (w.SetHeaderTypeToUInt64 if header == "64" else w.SetHeaderTypeToUInt32)()
    (w.SetIdTypeToInt64 if ids == "64" else w.SetIdTypeToInt32)()
    (w.SetByteOrderToBigEndian if order == "be" else w.SetByteOrderToLittleEndian)()
    if block:
        w.SetBlockSize(block)


def combinations():
    for mode in ["ascii", "binary", "appended", "appended64"]:
        for comp in (["none"] if mode == "ascii" else ["none", "zlib", "lz4", "lzma"]):
            for header in (["32"] if mode == "ascii" else ["32", "64"]):
                for ids in ["32", "64"]:
                    for order in (["le"] if mode == "ascii" else ["le", "be"]):
                        yield mode, comp, header, ids, order


def write_all(name, data, writer_class, ext, block=None, every=1):
    for k, combo in enumerate(combinations()):
        if k % every:
            continue
        fname = "%s_%s.%s" % (name, "_".join(combo), ext)
        w = writer_class()
        w.SetInputData(data)
        w.SetFileName(os.path.join(out, fname))
        configure(w, *combo, block=block)
        assert w.Write() == 1, fname
        reference["files"].append({"file": fname, "mesh": name, "encoding": "_".join(combo)})


# --- unstructured: the mixed mesh and spx in every encoding
mixed = mixed_mesh()
reference["meshes"]["mixed"] = describe(mixed)
write_all("mixed", mixed, vtkXMLUnstructuredGridWriter, "vtu", block=64)

reader = vtkUnstructuredGridReader()
reader.SetFileName(spx_path)
reader.Update()
spx = reader.GetOutput()
reference["meshes"]["spx"] = {"points": spx.GetNumberOfPoints(), "cells": spx.GetNumberOfCells()}
write_all("spx", spx, vtkXMLUnstructuredGridWriter, "vtu")


# --- structured kinds
def fill_structured(ds, n_points, n_cells):
    f = vtkDoubleArray(); f.SetName("f")
    v = vtkFloatArray(); v.SetName("v"); v.SetNumberOfComponents(3)
    for i in range(n_points):
        x, y, z = ds.GetPoint(i)
        f.InsertNextValue(x - y * y + 3 * z)
        v.InsertNextTuple3(i, -i, 0.5 * i)
    c = vtkIntArray(); c.SetName("cellid")
    for i in range(n_cells):
        c.InsertNextValue(1000 - i)
    ds.GetPointData().AddArray(f)
    ds.GetPointData().AddArray(v)
    ds.GetPointData().SetActiveScalars("f")
    ds.GetCellData().AddArray(c)


dims = (5, 4, 3)
sg = vtkStructuredGrid()
sg.SetDimensions(*dims)
sp = vtkPoints()
for k in range(dims[2]):
    for j in range(dims[1]):
        for i in range(dims[0]):
            sp.InsertNextPoint(i + 0.1 * j * j, j + 0.05 * k, k * (1 + 0.02 * i))
sg.SetPoints(sp)
fill_structured(sg, sg.GetNumberOfPoints(), sg.GetNumberOfCells())

rg = vtkRectilinearGrid()
rg.SetDimensions(*dims)
for setter, vals in ((rg.SetXCoordinates, [0, 0.5, 1.5, 3, 5]), (rg.SetYCoordinates, [-1, 0, 2, 2.5]),
                     (rg.SetZCoordinates, [10, 11, 13])):
    a = vtkDoubleArray()
    for x in vals:
        a.InsertNextValue(x)
    setter(a)
fill_structured(rg, rg.GetNumberOfPoints(), rg.GetNumberOfCells())

img = vtkImageData()
img.SetExtent(2, 6, 0, 3, 1, 3)  # an extent not starting at 0
img.SetOrigin(1, 2, 3)
img.SetSpacing(0.5, 1, 2)
rot = vtkMatrix3x3()
for r, row in enumerate([[0, -1, 0], [1, 0, 0], [0, 0, 1]]):
    for c, x in enumerate(row):
        rot.SetElement(r, c, x)
img.SetDirectionMatrix(rot)
fill_structured(img, img.GetNumberOfPoints(), img.GetNumberOfCells())

for name, ds, wc, ext in (("sgrid", sg, vtkXMLStructuredGridWriter, "vts"),
                          ("rgrid", rg, vtkXMLRectilinearGridWriter, "vtr"),
                          ("image", img, vtkXMLImageDataWriter, "vti")):
    reference["meshes"][name] = describe(ds, dims)
    write_all(name, ds, wc, ext, every=7)

# --- parallel files: several pieces that share their interface points
pieces = vtkExtractUnstructuredGridPiece()
pieces.SetInputConnection(reader.GetOutputPort())
pw = vtkXMLPUnstructuredGridWriter()
pw.SetInputConnection(pieces.GetOutputPort())
pw.SetFileName(os.path.join(out, "spx4.pvtu"))
pw.SetNumberOfPieces(4)
pw.SetStartPiece(0)
pw.SetEndPiece(3)
pw.SetCompressorTypeToZLib()
assert pw.Write() == 1

source = vtkRTAnalyticSource()
source.SetWholeExtent(0, 11, 0, 8, 0, 6)
source.Update()
reference["meshes"]["wavelet"] = describe(source.GetOutput(), (12, 9, 7))
to_sg = vtkImageDataToPointSet()
to_sg.SetInputConnection(source.GetOutputPort())
for name, wc, src in (("wavelet3.pvts", vtkXMLPStructuredGridWriter, to_sg),
                      ("wavelet3.pvti", vtkXMLPImageDataWriter, source)):
    w = wc()
    w.SetInputConnection(src.GetOutputPort())
    w.SetFileName(os.path.join(out, name))
    w.SetNumberOfPieces(3)
    w.SetStartPiece(0)
    w.SetEndPiece(2)
    w.SetDataModeToBinary()
    assert w.Write() == 1
single = vtkXMLImageDataWriter()
single.SetInputConnection(source.GetOutputPort())
single.SetFileName(os.path.join(out, "wavelet.vti"))
assert single.Write() == 1

with open(os.path.join(out, "reference.json"), "w") as f:
    json.dump(reference, f)
print("wrote", len(reference["files"]), "files")
