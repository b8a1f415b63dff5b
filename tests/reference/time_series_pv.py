"""Writes time series with ParaView's own writers, for
tests/test_time_series.cpp: a temporal programmable source (a 9x8x7-point
image whose point array "f" and cell array "g" change with time; 5 steps)
split into tets by Tetrahedralize, saved
  OUT/fixed.pvd      by SaveData with every time step (a .pvd and its .vtu files),
  OUT/num_NNNN.vtu   one file per step by the XML unstructured grid writer (a file series),
  OUT/moving.pvd     ParaView's example TimeSource growing (its geometry changes per step),
and OUT/values.json: per step of fixed.pvd, the time and the point and cell
values as ParaView's pipeline holds them (fetched, not read back from the
files). Usage: pvpython time_series_pv.py OUT"""
import json
import sys

from paraview import servermanager
from paraview.simple import (ProgrammableSource, SaveData, Tetrahedralize, TimeSource,
                             XMLUnstructuredGridWriter)
from vtkmodules.util.numpy_support import vtk_to_numpy

out = sys.argv[1]
TIMES = [0.0, 0.25, 0.5, 1.0, 2.0]
source = ProgrammableSource(OutputDataSetType="vtkImageData")
source.ScriptRequestInformation = """
executive = self.GetExecutive()
info = executive.GetOutputInformation(0)
info.Set(executive.WHOLE_EXTENT(), 0, 8, 0, 7, 0, 6)
info.Set(executive.TIME_STEPS(), %r, %d)
info.Set(executive.TIME_RANGE(), [%r, %r], 2)
""" % (TIMES, len(TIMES), TIMES[0], TIMES[-1])
source.Script = """
import math
from vtkmodules.vtkCommonCore import vtkDoubleArray
executive = self.GetExecutive()
info = executive.GetOutputInformation(0)
t = info.Get(executive.UPDATE_TIME_STEP()) if info.Has(executive.UPDATE_TIME_STEP()) else 0.0
image = self.GetOutput()
image.SetExtent(0, 8, 0, 7, 0, 6)
image.SetSpacing(0.5, 0.4, 0.3)
f = vtkDoubleArray()
f.SetName("f")
for p in range(image.GetNumberOfPoints()):
    x, y, z = image.GetPoint(p)
    f.InsertNextValue(math.sin(2 * x + t) * math.cos(y) + z * (1 + t))
g = vtkDoubleArray()
g.SetName("g")
for c in range(image.GetNumberOfCells()):
    g.InsertNextValue(math.cos(0.37 * c + 3 * t))
image.GetPointData().AddArray(f)
image.GetCellData().AddArray(g)
"""
tets = Tetrahedralize(Input=source)
times = TIMES
SaveData(out + "/fixed.pvd", proxy=tets, WriteTimeSteps=1)
values = []
for k, t in enumerate(times):
    writer = XMLUnstructuredGridWriter(Input=tets, FileName="%s/num_%04d.vtu" % (out, k))
    writer.UpdatePipeline(t)
    tets.UpdatePipeline(t)
    data = servermanager.Fetch(tets)
    values.append({
        "time": t,
        "points": data.GetNumberOfPoints(),
        "f": vtk_to_numpy(data.GetPointData().GetArray("f")).tolist(),
        "g": vtk_to_numpy(data.GetCellData().GetArray("g")).tolist(),
    })
grow = Tetrahedralize(Input=TimeSource(Growing=1))
SaveData(out + "/moving.pvd", proxy=grow, WriteTimeSteps=1)
with open(out + "/values.json", "w") as f:
    json.dump(values, f)
