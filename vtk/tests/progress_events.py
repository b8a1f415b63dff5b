"""The mapper fires vtkAlgorithm progress events (ProgressEvent) during a
Render, so ParaView's progress bar moves while a large mesh is split,
prepared and rendered.

The first Render of a hexahedral image (split into tets, Prep.I, a frame)
must report from 0 to 1 without going back, with the three stages' texts
(GetProgressText) in order (the pipeline's own events, without a text,
aside); a second Render from another side (no new
preparation) reports its frame from 0 to 1 again. Run with ParaView's VTK
under xvfb-run.
"""
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

N = 24
i, j, k = np.meshgrid(np.arange(N), np.arange(N), np.arange(N), indexing="ij")
field = np.sin(0.3 * i) * np.cos(0.2 * j) + 0.05 * k
data = vtkImageData()
data.SetDimensions(N, N, N)
array = numpy_to_vtk(field.transpose(2, 1, 0).ravel().astype(np.float64), deep=True)
array.SetName("f")
data.GetPointData().SetScalars(array)

color = vtkColorTransferFunction()
color.AddRGBPoint(-1, 0, 0, 1)
color.AddRGBPoint(2, 1, 0, 0)
opacity = vtkPiecewiseFunction()
opacity.AddPoint(-1, 0.05)
opacity.AddPoint(2, 0.3)
prop = vtkVolumeProperty()
prop.SetColor(color)
prop.SetScalarOpacity(opacity)
mapper = vtkTetcastVolumeMapper()
# (one thread: the events come from the thread that renders, each time it
# finishes a tile, so their count would depend on its share of the tiles)
mapper.SetNumberOfThreads(1)
mapper.SetInputData(data)
events = []
mapper.AddObserver(vtkCommand.ProgressEvent,
                   lambda caller, event: events.append((caller.GetProgressText(), caller.GetProgress())))
volume = vtkVolume()
volume.SetMapper(mapper)
volume.SetProperty(prop)
renderer = vtkRenderer()
renderer.AddVolume(volume)
window = offscreen_window(renderer, 160, 120)
renderer.ResetCamera()


def check(what, got, texts):
    # (the pipeline's own events, when the mapper updates its input, carry no text)
    got = [(t, f) for t, f in got if t is not None]
    fractions = [f for _, f in got]
    seen = [t for n, (t, _) in enumerate(got) if n == 0 or t != got[n - 1][0]]
    ok = (len(fractions) >= 5 and fractions[-1] == 1 and min(fractions) >= 0 and
          all(a <= b for a, b in zip(fractions, fractions[1:])) and seen == texts)
    print("%s: %d events, from %.3f to %.3f, stages %s%s" % (
        what, len(fractions), fractions[0] if fractions else -1, fractions[-1] if fractions else -1, seen,
        "" if ok else "  FAILED (want %s, never going back, ending at 1)" % texts))
    return ok


window.Render()
first = check("first Render", events,
              ["tetcast: splitting cells", "tetcast: preparing", "tetcast: rendering"])
del events[:]
renderer.GetActiveCamera().Azimuth(40)
window.Render()
second = check("second Render", events, ["tetcast: rendering"])
window.Finalize()
sys.exit(0 if first and second else 1)
