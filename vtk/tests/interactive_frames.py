"""Interactive frames at reduced resolution, still frames at full.

A window asking for 10 000 frames a second (an interactive frame: the volume
is allocated far less time than a full frame takes) must be ray cast on every
4th pixel (MaximumImageSampleDistance) in x and y: about a 16th of the pixels
in the mesh, drawn magnified over the whole viewport, close to the full
image (>= 35 dB; ending the reduced rays at no depth at all gave 28.5 dB
with the sphere). The still frame after it (VTK's still update rate) must be
at full resolution again and equal to the first one. The same with an opaque
sphere inside the volume, off centre (the reduced frame ends its rays at
the depth buffer sampled under its pixels). Run with ParaView's VTK under
xvfb-run.
"""
import math
import sys

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty, vtkWindowToImageFilter

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

source = vtkRTAnalyticSource()
source.SetWholeExtent(-8, 8, -8, 8, -8, 8)
source.Update()
lo, hi = source.GetOutput().GetPointData().GetScalars().GetRange()
color = vtkColorTransferFunction()
color.AddRGBPoint(lo, 0.23, 0.30, 0.75)
color.AddRGBPoint(hi, 0.71, 0.02, 0.15)
opacity = vtkPiecewiseFunction()
opacity.AddPoint(lo, 0.02)
opacity.AddPoint(hi, 0.3)
prop = vtkVolumeProperty()
prop.SetColor(color)
prop.SetScalarOpacity(opacity)
mapper = vtkTetcastVolumeMapper()
mapper.SetInputConnection(source.GetOutputPort())
volume = vtkVolume()
volume.SetMapper(mapper)
volume.SetProperty(prop)
renderer = vtkRenderer()
renderer.AddVolume(volume)
window = offscreen_window(renderer, 256, 256)
renderer.ResetCamera()
renderer.GetActiveCamera().Azimuth(30)
renderer.ResetCameraClippingRange()


def frame(rate):
    window.SetDesiredUpdateRate(rate)
    window.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.ReadFrontBufferOff()
    grab.Update()
    rgb = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())[:, :3].astype(float) / 255
    return rgb, mapper.GetLastImageSampleDistance(), mapper.GetLastActivePixels()


def psnr(a, b):
    mse = ((a - b) ** 2).mean()
    return 99.0 if mse == 0 else 10 * math.log10(1 / mse)


still_rate = window.GetDesiredUpdateRate()
ok = True
for scene in ("volume", "volume and sphere"):
    if scene == "volume and sphere":
        sphere = vtkSphereSource()
        sphere.SetCenter(3, -2, 1)
        sphere.SetRadius(3.5)
        sphere.SetThetaResolution(32)
        sphere.SetPhiResolution(32)
        sphere_mapper = vtkPolyDataMapper()
        sphere_mapper.SetInputConnection(sphere.GetOutputPort())
        actor = vtkActor()
        actor.SetMapper(sphere_mapper)
        actor.GetProperty().SetColor(0.9, 0.9, 0.2)
        renderer.AddActor(actor)
    full, k_full, pixels_full = frame(still_rate)
    fast, k_fast, pixels_fast = frame(1e4)
    again, k_again, pixels_again = frame(still_rate)
    print("%s: still: every %d pixel(s), %d pixels in the mesh, mean RGB %.3f" % (
        scene, k_full, pixels_full, full.mean()))
    print("%s: interactive: every %d pixel(s), %d pixels in the mesh, PSNR %.1f dB against still" % (
        scene, k_fast, pixels_fast, psnr(full, fast)))
    print("%s: still again: every %d pixel(s), PSNR %.1f dB against the first" % (scene, k_again, psnr(full, again)))
    ok &= (k_full == 1 and full.mean() > 0.02 and k_fast == 4 and pixels_fast < pixels_full / 10 and
           psnr(full, fast) >= 35 and k_again == 1 and psnr(full, again) >= 50)
sys.exit(0 if ok else 1)
