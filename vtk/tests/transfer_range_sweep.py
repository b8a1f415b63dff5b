"""Every data range renders, and a refusal shows in the view.

1. 300 random data ranges (offsets and widths over many orders of magnitude)
   with a diverging colour map (two or three points, Diverging colour space,
   as ParaView's Cool to Warm) and an opacity ramp over the range: each
   frame of vtkTetcastVolumeMapper must show the volume (mean RGB well above
   the black background). The conversion maps the range onto tetcast's
   [0, 255]; the end points must land inside it whatever the rounding.
2. An input the mapper cannot render (no scalars): the view must say so in
   text drawn over the viewport, not stay silently empty.

Run with ParaView's VTK under xvfb-run, the build's python/ on PYTHONPATH.
"""
import random
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
import vtkmodules.vtkRenderingFreeType  # noqa: F401 (text rendering)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty, vtkWindowToImageFilter

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

SIZE = 48
N = 6  # points per side of the image data


def grab(window):
    window.Render()
    grabber = vtkWindowToImageFilter()
    grabber.SetInput(window)
    grabber.ReadFrontBufferOff()
    grabber.Update()
    image = grabber.GetOutput()
    return vtk_to_numpy(image.GetPointData().GetScalars())[:, :3].astype(float) / 255


def main():
    rng = random.Random(25)
    data = vtkImageData()
    data.SetDimensions(N, N, N)
    i, j, k = np.meshgrid(np.arange(N), np.arange(N), np.arange(N), indexing="ij")
    ramp = ((i + 0.7 * j + 0.4 * k) / ((N - 1) * 2.1)).transpose(2, 1, 0).ravel()  # x fastest

    color = vtkColorTransferFunction()
    opacity = vtkPiecewiseFunction()
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    mapper = vtkTetcastVolumeMapper()
    mapper.SetInputData(data)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    window = offscreen_window(renderer, SIZE, SIZE)
    renderer.ResetCamera()
    renderer.GetActiveCamera().Azimuth(25)
    renderer.GetActiveCamera().Elevation(15)
    renderer.ResetCameraClippingRange()

    blank = []
    cases = 300
    for case in range(cases):
        # Offsets and widths from 1e-6 to 1e6, of either sign: the rounding
        # of 255 * (x - lo) / (hi - lo) differs from case to case.
        lo = rng.uniform(-1, 1) * 10 ** rng.uniform(-6, 6)
        hi = lo + abs(lo) * 10 ** rng.uniform(-7, 1) + 10 ** rng.uniform(-6, 6) * rng.random()
        if not hi > lo:
            hi = lo + 1
        values = lo + (hi - lo) * ramp
        values[0], values[-1] = lo, hi
        array = numpy_to_vtk(values.astype(np.float64), deep=True)
        array.SetName("s")
        data.GetPointData().SetScalars(array)
        data.Modified()
        color.RemoveAllPoints()
        color.SetColorSpaceToDiverging()
        color.AddRGBPoint(lo, 0.23, 0.299, 0.754)
        if case % 2:
            color.AddRGBPoint(lo + 0.5 * (hi - lo), 0.865, 0.865, 0.865)
        color.AddRGBPoint(hi, 0.706, 0.016, 0.150)
        opacity.RemoveAllPoints()
        opacity.AddPoint(lo, 0.3)
        opacity.AddPoint(hi, 0.9)
        rgb = grab(window)
        if rgb.mean() < 0.05:
            blank.append((case, repr(lo), repr(hi), round(rgb.mean(), 4)))
    print("%d of %d ranges rendered blank" % (len(blank), cases))
    for b in blank[:10]:
        print("  case %d: range [%s, %s], mean RGB %s" % b)

    # No scalars: refused, and said in the view.
    data.GetPointData().RemoveArray("s")
    data.Modified()
    rgb = grab(window)
    lit = (rgb.max(axis=1) > 0.5).sum()
    print("without scalars: %d pixels of text in the view" % lit)
    failed = bool(blank) or lit < 10
    sys.exit(1 if failed else 0)


main()
