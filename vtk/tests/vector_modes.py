"""Multi-component arrays render as the colour transfer function maps them.

A three-component point array V on image data, its colour function set to
component X, Y, Z or to the magnitude (vtkScalarsToColors VectorMode and
VectorComponent, what ParaView's colour map sets) and rescaled to that
range: each image must equal the image of the same mapper given that
component, or the magnitude, as a one-component array computed here in
numpy (PSNR >= 50 dB), and the four must differ from each other (< 30 dB).
The mapper's own SetVectorModeToMagnitude and SetVectorComponent override
the colour function. Run with ParaView's VTK under xvfb-run.
"""
import math
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty, vtkWindowToImageFilter

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

N = 9
i, j, k = np.meshgrid(np.arange(N), np.arange(N), np.arange(N), indexing="ij")
flat = lambda a: a.transpose(2, 1, 0).ravel().astype(np.float64)  # noqa: E731 (x fastest)
vx, vy, vz = flat(np.sin(0.5 * i) + 0.1 * j), flat(np.cos(0.4 * j) * k / N), flat(0.2 * k - 0.05 * i * j)
vectors = np.stack([vx, vy, vz], axis=1)
references = {"X": vx, "Y": vy, "Z": vz, "Magnitude": np.sqrt((vectors ** 2).sum(axis=1))}


def image_data(values, name):
    data = vtkImageData()
    data.SetDimensions(N, N, N)
    array = numpy_to_vtk(values, deep=True)
    array.SetName(name)
    data.GetPointData().SetScalars(array)
    return data


def render(data, color, mapper=None):
    lo_hi = color.GetRange()
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo_hi[0], 0.05)
    opacity.AddPoint(lo_hi[1], 0.6)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(2.0)
    mapper = mapper or vtkTetcastVolumeMapper()
    mapper.SetInputData(data)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    window = offscreen_window(renderer, 96, 96)
    renderer.ResetCamera()
    renderer.GetActiveCamera().Azimuth(30)
    renderer.GetActiveCamera().Elevation(20)
    renderer.ResetCameraClippingRange()
    window.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    rgb = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())[:, :3].astype(float) / 255
    window.Finalize()
    return rgb


def psnr(a, b):
    mse = ((a - b) ** 2).mean()
    return 99.0 if mse == 0 else 10 * math.log10(1 / mse)


def color_function(values, mode=None):
    lo, hi = float(values.min()), float(values.max())
    color = vtkColorTransferFunction()
    color.AddRGBPoint(lo, 0.1, 0.2, 0.9)
    color.AddRGBPoint(0.5 * (lo + hi), 0.2, 0.9, 0.3)
    color.AddRGBPoint(hi, 0.95, 0.2, 0.1)
    if mode == "Magnitude":
        color.SetVectorModeToMagnitude()
    elif mode is not None:
        color.SetVectorModeToComponent()
        color.SetVectorComponent("XYZ".index(mode))
    return color


failed = False
vector_data = image_data(vectors, "V")
images = {}
for mode, values in references.items():
    images[mode] = render(vector_data, color_function(values, mode))
    reference = render(image_data(values, "V_" + mode), color_function(values))
    p = psnr(reference, images[mode])
    ok = p >= 50 and reference.mean() > 0.02
    failed |= not ok
    print("V %-9s against the %s array: PSNR %.1f dB, mean RGB %.3f%s" % (
        mode, mode, p, reference.mean(), "" if ok else "  FAILED"))
modes = list(images)
for a in range(len(modes)):
    for b in range(a + 1, len(modes)):
        p = psnr(images[modes[a]], images[modes[b]])
        ok = p < 30
        failed |= not ok
        print("V %s against V %s: PSNR %.1f dB (must differ)%s" % (modes[a], modes[b], p, "" if ok else "  FAILED"))

# The mapper's own mode wins over the colour function's.
mapper = vtkTetcastVolumeMapper()
mapper.SetVectorModeToMagnitude()
p = psnr(render(vector_data, color_function(references["Magnitude"], "X"), mapper), images["Magnitude"])
failed |= p < 50
print("mapper MAGNITUDE over a colour function on X: PSNR %.1f dB against Magnitude" % p)
mapper = vtkTetcastVolumeMapper()
mapper.SetVectorComponent(2)
p = psnr(render(vector_data, color_function(references["Z"], "Magnitude"), mapper), images["Z"])
failed |= p < 50
print("mapper SetVectorComponent(2) over a colour function on Magnitude: PSNR %.1f dB against Z" % p)
sys.exit(1 if failed else 0)
