"""The mapper honours SetBlendMode, against analytic values.

A linear field s = x + 2y + 3z on image data (0..8 in each direction),
seen along z with a parallel camera: every ray through the interior
crosses the whole depth 8, so the field's maximum along it exceeds the
minimum by 24 and the mean by 12. The colour map is red = s over the data
range [0, 48] with a constant opacity o per unit length (OpacityPerUnitLength
on), so the maximum, minimum and average images show red = o s / 48 over
black: maximum - minimum = o / 2 and average - minimum = o / 4 in every
interior pixel (8-bit: within 2/255). ISOSURFACE_BLEND with the property's
isosurface value 24 (crossed by every interior ray) is opaque, red 0.5. A
blend mode tetcast does not have (SLICE_BLEND) is refused with an error. Run with ParaView's VTK under
xvfb-run.
"""
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty, vtkWindowToImageFilter
from vtkmodules.vtkRenderingVolume import vtkVolumeMapper

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

N = 9
OPACITY = 0.6
i, j, k = np.meshgrid(np.arange(N), np.arange(N), np.arange(N), indexing="ij")
field = (i + 2 * j + 3 * k).transpose(2, 1, 0).ravel().astype(np.float64)  # x fastest

data = vtkImageData()
data.SetDimensions(N, N, N)
array = numpy_to_vtk(field, deep=True)
array.SetName("s")
data.GetPointData().SetScalars(array)


def render(mode, errors=None, iso=None):
    color = vtkColorTransferFunction()
    color.AddRGBPoint(0, 0, 0, 0)
    color.AddRGBPoint(48, 1, 0, 0)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(0, OPACITY)
    opacity.AddPoint(48, OPACITY)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    for n, value in enumerate(iso or []):
        prop.GetIsoSurfaceValues().SetValue(n, value)
    mapper = vtkTetcastVolumeMapper()
    mapper.SetOpacityPerUnitLength(1)
    mapper.SetBlendMode(mode)
    mapper.SetInputData(data)
    if errors is not None:
        mapper.AddObserver(vtkCommand.ErrorEvent, lambda *args: errors.append(args))
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    window = offscreen_window(renderer, 64, 64)
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOn()
    camera.SetFocalPoint(4, 4, 4)
    camera.SetPosition(4, 4, 30)
    camera.SetViewUp(0, 1, 0)
    camera.SetParallelScale(5)
    renderer.ResetCameraClippingRange()
    window.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    rgb = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())[:, :3].astype(float) / 255
    window.Finalize()
    return rgb.reshape(64, 64, 3)


images = {m: render(getattr(vtkVolumeMapper, m))
          for m in ("MAXIMUM_INTENSITY_BLEND", "MINIMUM_INTENSITY_BLEND", "AVERAGE_INTENSITY_BLEND")}
# Interior pixels: the box spans x, y in [0, 8], pixels of 10/64 around the
# centre (4, 4); leave two pixels at the rim out.
inner = slice(32 - 22, 32 + 22)
red = {m: img[inner, inner, 0] for m, img in images.items()}
failed = False
for name, got, want in (
        ("maximum - minimum", red["MAXIMUM_INTENSITY_BLEND"] - red["MINIMUM_INTENSITY_BLEND"], OPACITY / 2),
        ("average - minimum", red["AVERAGE_INTENSITY_BLEND"] - red["MINIMUM_INTENSITY_BLEND"], OPACITY / 4)):
    worst = float(np.abs(got - want).max())
    ok = worst <= 2.5 / 255
    failed |= not ok
    print("%s: want %.4f, worst difference %.4f (%d pixels)%s" % (name, want, worst, got.size, "" if ok else "  FAILED"))
ok = float(images["MINIMUM_INTENSITY_BLEND"][inner, inner, 1:].max()) == 0
failed |= not ok
print("only red%s" % ("" if ok else "  FAILED"))
iso = render(vtkVolumeMapper.ISOSURFACE_BLEND, iso=[24.0])[inner, inner]
worst = float(np.abs(iso[..., 0] - 0.5).max())
ok = worst <= 2.5 / 255
failed |= not ok
print("isosurface at 24: red 0.5, worst difference %.4f%s" % (worst, "" if ok else "  FAILED"))
errors = []
render(vtkVolumeMapper.SLICE_BLEND, errors)
ok = len(errors) > 0
failed |= not ok
print("SLICE_BLEND refused with an error: %s%s" % (ok, "" if ok else "  FAILED"))
sys.exit(1 if failed else 0)
