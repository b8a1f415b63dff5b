"""Writes a small Exodus II file with VTK's vtkExodusIIWriter, for
tests/test_exodus_reader.cpp: two hexahedra, a wedge, a pyramid and a tet
sharing faces, point arrays "temperature" (scalar) and "velocity" (vector)
and a cell array "pressure", at the times 0.5, 1.0 and 1.5. The values are
functions of the point coordinates, cell number and time that the test
computes too:
  temperature = x + 2y + 3z + 10t        velocity = (x t, y t, z t)
  pressure    = 100 (cell number in the input) + t
Usage: exodus_vtk_writer.py OUTPUT"""
import sys

from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkPoints
from vtkmodules.vtkCommonDataModel import (VTK_HEXAHEDRON, VTK_PYRAMID, VTK_TETRA, VTK_WEDGE,
                                           vtkUnstructuredGrid)
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline
from vtkmodules.util.vtkAlgorithm import VTKPythonAlgorithmBase
from vtkmodules.vtkIOExodus import vtkExodusIIWriter

TIMES = [0.5, 1.0, 1.5]
POINTS = [(x, y, z) for z in (0.0, 1.0) for y in (0.0, 1.0) for x in (0.0, 1.0, 2.0)]  # 12 points
POINTS += [(1.0, 0.0, 2.0), (1.0, 1.0, 2.0), (0.5, 0.5, -1.0), (3.0, 0.5, 0.5)]          # 12..15
CELLS = [
    (VTK_HEXAHEDRON, [0, 1, 4, 3, 6, 7, 10, 9]),
    (VTK_HEXAHEDRON, [1, 2, 5, 4, 7, 8, 11, 10]),
    (VTK_WEDGE, [6, 7, 12, 9, 10, 13]),
    (VTK_PYRAMID, [0, 3, 4, 1, 14]),
    (VTK_TETRA, [2, 5, 8, 15]),
]


class Source(VTKPythonAlgorithmBase):
    def __init__(self):
        super().__init__(nInputPorts=0, nOutputPorts=1, outputType="vtkUnstructuredGrid")

    def RequestInformation(self, request, inInfo, outInfo):
        info = outInfo.GetInformationObject(0)
        info.Set(vtkStreamingDemandDrivenPipeline.TIME_STEPS(), TIMES, len(TIMES))
        info.Set(vtkStreamingDemandDrivenPipeline.TIME_RANGE(), [TIMES[0], TIMES[-1]], 2)
        return 1

    def RequestData(self, request, inInfo, outInfo):
        info = outInfo.GetInformationObject(0)
        t = info.Get(vtkStreamingDemandDrivenPipeline.UPDATE_TIME_STEP()) if info.Has(
            vtkStreamingDemandDrivenPipeline.UPDATE_TIME_STEP()) else TIMES[0]
        grid = vtkUnstructuredGrid.GetData(outInfo)
        points = vtkPoints()
        points.SetDataTypeToDouble()
        temperature = vtkDoubleArray()
        temperature.SetName("temperature")
        velocity = vtkDoubleArray()
        velocity.SetName("velocity")
        velocity.SetNumberOfComponents(3)
        for x, y, z in POINTS:
            points.InsertNextPoint(x, y, z)
            temperature.InsertNextValue(x + 2 * y + 3 * z + 10 * t)
            velocity.InsertNextTuple3(x * t, y * t, z * t)
        grid.SetPoints(points)
        grid.Allocate(len(CELLS))
        pressure = vtkDoubleArray()
        pressure.SetName("pressure")
        for n, (kind, ids) in enumerate(CELLS):
            grid.InsertNextCell(kind, len(ids), ids)
            pressure.InsertNextValue(100 * n + t)
        grid.GetPointData().AddArray(temperature)
        grid.GetPointData().AddArray(velocity)
        grid.GetCellData().AddArray(pressure)
        grid.GetInformation().Set(grid.DATA_TIME_STEP(), t)
        return 1


writer = vtkExodusIIWriter()
writer.SetFileName(sys.argv[1])
source = Source()
writer.SetInputConnection(source.GetOutputPort())
writer.WriteAllTimeStepsOn()
writer.Write()
