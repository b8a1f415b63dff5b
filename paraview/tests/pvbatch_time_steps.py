"""ParaView's animation over a .pvd series keeps the tetcast preparation.

    pvbatch pvbatch_time_steps.py PLUGIN OUT_DIR

Writes a temporal source (a programmable image source whose point array
changes with time, split into tets) as a .pvd with SaveData, opens it with
ParaView's reader, shows it as a tetcast volume and renders every time step
of the animation. The mapper's log (TETCAST_VTK_LOG, on standard error,
redirected to a file here) must say it prepared the mesh once and put new
scalars on it at every later step; each step's screenshot must differ from
the previous one. Exit status 0 on success.
"""
import builtins
import os
import sys

plugin, out = sys.argv[1:3]
os.makedirs(out, exist_ok=True)
os.environ["TETCAST_VTK_LOG"] = "1"
log_path = os.path.join(out, "mapper.log")
log_fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
saved_stderr = os.dup(2)
os.dup2(log_fd, 2)

from paraview.simple import (ColorBy, CreateView, GetAnimationScene, GetColorTransferFunction, LoadPlugin,  # noqa: E402
                             OpenDataFile, ProgrammableSource, Render, SaveData, SaveScreenshot, Show,
                             Tetrahedralize)
from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

TIMES = [0.0, 0.5, 1.0, 1.5]
source = ProgrammableSource(OutputDataSetType="vtkImageData")
source.ScriptRequestInformation = """
executive = self.GetExecutive()
info = executive.GetOutputInformation(0)
info.Set(executive.WHOLE_EXTENT(), 0, 10, 0, 9, 0, 8)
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
image.SetExtent(0, 10, 0, 9, 0, 8)
f = vtkDoubleArray()
f.SetName("f")
for p in range(image.GetNumberOfPoints()):
    x, y, z = image.GetPoint(p)
    f.InsertNextValue(math.sin(0.6 * x + 2 * t) * math.cos(0.4 * y) + 0.1 * z)
image.GetPointData().AddArray(f)
"""
pvd = os.path.join(out, "series.pvd")
SaveData(pvd, proxy=Tetrahedralize(Input=source), WriteTimeSteps=1)

LoadPlugin(plugin, remote=True)
view = CreateView("RenderView")
view.ViewSize = [160, 120]
view.OrientationAxesVisibility = 0
reader = OpenDataFile(pvd)
reader.UpdatePipeline(TIMES[0])
display = Show(reader, view)
display.Representation = "tetcast volume"
ColorBy(display, ("POINTS", "f"))
GetColorTransferFunction("f").RescaleTransferFunction(-1.2, 1.9)
scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
shots = []
for k, t in enumerate(TIMES):
    scene.AnimationTime = t
    Render(view)
    shot = os.path.join(out, "step_%d.png" % k)
    SaveScreenshot(shot, view, ImageResolution=[160, 120])
    shots.append(shot)

os.dup2(saved_stderr, 2)
os.close(log_fd)
lines = open(log_path).read().splitlines()
prepared = [line for line in lines if "vtkTetcastVolumeMapper: prepared" in line]
replaced = [line for line in lines if "new scalars on the prepared mesh" in line]
print("mapper log: %d preparations, %d scalar changes" % (len(prepared), len(replaced)))


def pixels(path):
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())


images = [pixels(s) for s in shots]
# (builtins': pvbatch's namespace has VTK's numpy algorithms under these names)
changed = builtins.all(bool((images[k] != images[k - 1]).any()) for k in range(1, len(images)))
print("every step's image differs from the one before: %s" % changed)
ok = len(prepared) == 1 and len(replaced) >= len(TIMES) - 1 and changed
sys.exit(0 if ok else 1)
