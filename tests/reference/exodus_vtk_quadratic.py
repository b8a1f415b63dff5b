"""Writes one cell of every quadratic type Exodus II and VTK share, each in
its own element block, with VTK's vtkExodusIIWriter, for
tests/test_exodus_reader.cpp: quadratic tetra, hexahedron (20 and 27
nodes), wedge (15 and 18), pyramid (13). The points are the cells'
parametric coordinates, shifted apart, so every node is distinct. The
writer names the 27- and 18-node blocks "unknown cell type"; they are
renamed HEX27 and WEDGE18 (with netCDF4). The test compares its reading
with vtkExodusIIReader's, whose node order is VTK's.
Usage: exodus_vtk_quadratic.py OUTPUT"""
import sys

import netCDF4
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import (VTK_BIQUADRATIC_QUADRATIC_WEDGE, VTK_QUADRATIC_HEXAHEDRON,
                                           VTK_QUADRATIC_PYRAMID, VTK_QUADRATIC_TETRA, VTK_QUADRATIC_WEDGE,
                                           VTK_TRIQUADRATIC_HEXAHEDRON, vtkGenericCell, vtkUnstructuredGrid)
from vtkmodules.vtkIOExodus import vtkExodusIIWriter

TYPES = [VTK_QUADRATIC_TETRA, VTK_QUADRATIC_HEXAHEDRON, VTK_TRIQUADRATIC_HEXAHEDRON, VTK_QUADRATIC_WEDGE,
         VTK_BIQUADRATIC_QUADRATIC_WEDGE, VTK_QUADRATIC_PYRAMID]
grid = vtkUnstructuredGrid()
points = vtkPoints()
points.SetDataTypeToDouble()
for n, kind in enumerate(TYPES):
    cell = vtkGenericCell()
    cell.SetCellType(kind)
    pc = cell.GetParametricCoords()
    ids = []
    for i in range(cell.GetNumberOfPoints()):
        ids.append(points.InsertNextPoint(pc[3 * i] + 3 * n, pc[3 * i + 1], pc[3 * i + 2]))
    grid.InsertNextCell(kind, len(ids), ids)
grid.SetPoints(points)
writer = vtkExodusIIWriter()
writer.SetFileName(sys.argv[1])
writer.SetInputData(grid)
writer.Write()

with netCDF4.Dataset(sys.argv[1], "a") as d:
    for name, var in d.variables.items():
        if name.startswith("connect") and var.elem_type == "unknown cell type":
            var.setncattr("elem_type", {27: "HEX27", 18: "WEDGE18"}[var.shape[1]])
