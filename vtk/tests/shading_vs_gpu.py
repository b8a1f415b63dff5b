"""vtkTetcastVolumeMapper with the volume property's ShadeOn against VTK's
GPU ray caster with ShadeOn on a vtkResampleToImage copy of the same data.

The data: a curvilinear structured grid whose boundary is a box (its inner
points moved, so the cells are not axis-aligned but the resampled image
covers exactly the grid's domain) with a smooth field. tetcast renders the
grid itself (split into tets, point data linear in each); the GPU mapper
the field resampled to a fine image (trilinear between its samples, its
normals by central differences). Both take the same volume property (the
scalar opacity per unit length: OpacityPerUnitLength on), the renderer's
headlight, parallel and perspective cameras. Asserted: the shaded images
(flat and smooth normals) agree within 28 dB PSNR (RGB over black), and
the unshaded ones too (the
set-up matches); our shaded image is far from VTK's unshaded one, so the
check fails when the shading is not applied. Run with ParaView's VTK under
xvfb-run, with the build's python/ directory on PYTHONPATH.
"""
import math
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray, vtkPoints
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction, vtkStructuredGrid
from vtkmodules.vtkFiltersCore import vtkResampleToImage
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty
from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLGPUVolumeRayCastMapper

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

WIDTH, HEIGHT = 240, 192
NI, NJ, NK = 21, 17, 15  # points; cells of 0.5 over [0, 10] x [0, 8] x [0, 7]
RESAMPLED = (161, 129, 113)  # samples of 1/16


def field(x, y, z):
    return math.sin(0.5 * x + 0.3) + math.cos(0.6 * y - 0.3 * z) + 0.05 * x * z


def grid():
    points = vtkPoints()
    values = vtkFloatArray()
    values.SetName("s")
    for k in range(NK):
        for j in range(NJ):
            for i in range(NI):
                x, y, z = 0.5 * i, 0.5 * j, 0.5 * k
                # Inner points moved by up to a fifth of a cell; the boundary stays the box.
                if 0 < i < NI - 1 and 0 < j < NJ - 1 and 0 < k < NK - 1:
                    x += 0.1 * math.sin(1.3 * j + 0.7 * k)
                    y += 0.1 * math.sin(0.9 * i + 1.1 * k)
                    z += 0.1 * math.sin(0.8 * i + 0.6 * j)
                points.InsertNextPoint(x, y, z)
                values.InsertNextValue(field(x, y, z))
    g = vtkStructuredGrid()
    g.SetDimensions(NI, NJ, NK)
    g.SetPoints(points)
    g.GetPointData().SetScalars(values)
    return g


def resampled(data):
    f = vtkResampleToImage()
    f.SetInputDataObject(data)
    f.SetSamplingDimensions(*RESAMPLED)
    f.UseInputBoundsOn()
    f.Update()
    image = f.GetOutput()
    image.GetPointData().SetActiveScalars("s")
    return image


def volume_property(lo, hi, shade):
    color = vtkColorTransferFunction()
    opacity = vtkPiecewiseFunction()
    for t, r, g, b, a in ((0, 0.2, 0.3, 1.0, 0.0), (0.45, 0.3, 1.0, 0.4, 0.05), (0.7, 1.0, 0.9, 0.3, 0.3),
                          (1, 1.0, 0.3, 0.2, 0.6)):
        color.AddRGBPoint(lo + t * (hi - lo), r, g, b)
        opacity.AddPoint(lo + t * (hi - lo), a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    prop.SetShade(1 if shade else 0)
    prop.SetAmbient(0.15)
    prop.SetDiffuse(0.85)
    prop.SetSpecular(0.0)
    return prop


def tetcast_mapper(smooth=False):
    mapper = vtkTetcastVolumeMapper()
    mapper.SetOpacityPerUnitLength(1)
    mapper.SetSmoothNormals(1 if smooth else 0)
    mapper.SetAutoAdjustImageSampleDistance(0)
    return mapper


def gpu_mapper():
    mapper = vtkOpenGLGPUVolumeRayCastMapper()
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(0.02)
    return mapper


def render(data, mapper, prop, perspective):
    mapper.SetInputData(data)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.SetBackground(0, 0, 0)
    renderer.AddVolume(volume)
    window = offscreen_window(renderer, WIDTH, HEIGHT)
    camera = renderer.GetActiveCamera()
    camera.SetFocalPoint(5, 4, 3.5)
    camera.SetPosition(5 - 26, 4 - 17, 3.5 + 20)
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    camera.SetParallelProjection(0 if perspective else 1)
    camera.SetParallelScale(8.5)
    renderer.ResetCameraClippingRange()
    window.Render()
    pixels = vtkFloatArray()
    window.GetRGBAPixelData(0, 0, WIDTH - 1, HEIGHT - 1, 1, pixels)
    image = vtk_to_numpy(pixels).reshape(HEIGHT, WIDTH, 4)[:, :, :3].astype(np.float64)
    window.Finalize()
    return image


def psnr(a, b):
    mse = ((a - b) ** 2).mean()
    return 99.0 if mse == 0 else 10 * math.log10(1 / mse)


def main():
    data = grid()
    image = resampled(data)
    lo, hi = data.GetPointData().GetScalars().GetRange()
    failures = []
    for perspective in (False, True):
        view = "perspective" if perspective else "parallel"
        shaded = render(data, tetcast_mapper(), volume_property(lo, hi, True), perspective)
        smooth = render(data, tetcast_mapper(smooth=True), volume_property(lo, hi, True), perspective)
        gpu_shaded = render(image, gpu_mapper(), volume_property(lo, hi, True), perspective)
        plain = render(data, tetcast_mapper(), volume_property(lo, hi, False), perspective)
        gpu_plain = render(image, gpu_mapper(), volume_property(lo, hi, False), perspective)
        if gpu_plain.max() < 0.05:
            print("VTK's GPU mapper drew nothing here (no OpenGL 3.2?): skipped")
            return 77
        figures = {
            "shaded (flat normals) vs GPU shaded": (psnr(shaded, gpu_shaded), 28, True),
            "shaded (smooth normals) vs GPU shaded": (psnr(smooth, gpu_shaded), 28, True),
            "unshaded vs GPU unshaded": (psnr(plain, gpu_plain), 28, True),
            "shaded vs GPU unshaded": (psnr(shaded, gpu_plain), 28, False),
        }
        for name, (value, bound, above) in figures.items():
            ok = value >= bound if above else value < bound
            print("%s, %s: %.1f dB (%s %d dB)%s" % (view, name, value, ">=" if above else "<", bound,
                                                   "" if ok else "  FAILED"))
            if not ok:
                failures.append((view, name, value))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
