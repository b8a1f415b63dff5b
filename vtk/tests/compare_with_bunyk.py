"""vtkTetcastVolumeMapper against VTK's own ray caster.

Renders the same data, with the same camera and volume property, in the same
kind of render window, once with vtkTetcastVolumeMapper and once with
vtkUnstructuredGridVolumeRayCastMapper (Bunyk's ray cast function and the
linear ray integrator), and asserts that the images agree within 30 dB PSNR
(RGB over a black background), for a parallel and a perspective camera, for
tetrahedra (both mappers get the same ones) and for a curvilinear structured
grid (tetcast splits the vtkStructuredGrid itself; VTK gets it through
vtkDataSetTriangleFilter).

Then an opaque sphere inside the volume: both mappers must end their rays at
it. Inside the sphere's silhouette the images agree within 30 dB, while
tetcast without the depth buffer (IntermixIntersectingGeometry off) is far
from VTK there, so the check can fail.

Run with ParaView's VTK (Debian's /usr/bin/python3 and vtkmodules) under
xvfb-run, with the build's python/ directory on PYTHONPATH. Exit status 0 on
success; prints one line per comparison.
"""
import math
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray, vtkPoints
from vtkmodules.vtkCommonDataModel import VTK_HEXAHEDRON, vtkPiecewiseFunction, vtkStructuredGrid, \
    vtkUnstructuredGrid
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkFiltersSources import vtkSphereSource
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401 (the Bunyk mapper's image display helper)
from vtkmodules.vtkRenderingCore import vtkActor, vtkColorTransferFunction, vtkPolyDataMapper, \
    vtkRenderer, vtkVolume, vtkVolumeProperty
from vtkmodules.vtkRenderingVolume import vtkUnstructuredGridBunykRayCastFunction, \
    vtkUnstructuredGridLinearRayIntegrator, vtkUnstructuredGridVolumeRayCastMapper

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

WIDTH, HEIGHT = 240, 192
NI, NJ, NK = 11, 9, 8


def field(x, y, z):
    return math.sin(0.9 * x + 0.3) + math.cos(0.8 * y - 0.4 * z) + 0.1 * x * z


def grid_points():
    points = vtkPoints()
    values = vtkFloatArray()
    values.SetName("pressure")
    for k in range(NK):
        for j in range(NJ):
            for i in range(NI):
                # A smooth deformation that keeps the cells convex.
                x = i + 0.25 * math.sin(1.3 * j + 0.7 * k)
                y = j + 0.25 * math.sin(0.9 * i + 1.1 * k)
                z = k + 0.12 * math.sin(0.8 * i + 0.6 * j)
                points.InsertNextPoint(x, y, z)
                values.InsertNextValue(field(x, y, z))
    return points, values


def structured_grid():
    points, values = grid_points()
    grid = vtkStructuredGrid()
    grid.SetDimensions(NI, NJ, NK)
    grid.SetPoints(points)
    grid.GetPointData().SetScalars(values)
    return grid


def hexahedra():
    points, values = grid_points()
    grid = vtkUnstructuredGrid()
    grid.SetPoints(points)
    idx = lambda i, j, k: i + NI * (j + NJ * k)  # noqa: E731
    for k in range(NK - 1):
        for j in range(NJ - 1):
            for i in range(NI - 1):
                grid.InsertNextCell(VTK_HEXAHEDRON, 8, [
                    idx(i, j, k), idx(i + 1, j, k), idx(i + 1, j + 1, k), idx(i, j + 1, k),
                    idx(i, j, k + 1), idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1), idx(i, j + 1, k + 1)])
    grid.GetPointData().SetScalars(values)
    return grid


def tetrahedra(data):
    split = vtkDataSetTriangleFilter()
    split.SetInputData(data)
    split.TetrahedraOnlyOn()
    split.Update()
    return split.GetOutput()


def volume_property(lo, hi):
    color = vtkColorTransferFunction()
    opacity = vtkPiecewiseFunction()
    for t, r, g, b, a in ((0, 0.1, 0.2, 0.9, 0.02), (0.5, 0.2, 0.9, 0.3, 0.15), (1, 0.9, 0.2, 0.1, 0.4)):
        color.AddRGBPoint(lo + t * (hi - lo), r, g, b)
        opacity.AddPoint(lo + t * (hi - lo), a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    return prop


def bunyk_mapper():
    mapper = vtkUnstructuredGridVolumeRayCastMapper()
    mapper.SetRayCastFunction(vtkUnstructuredGridBunykRayCastFunction())
    mapper.SetRayIntegrator(vtkUnstructuredGridLinearRayIntegrator())
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetImageSampleDistance(1.0)
    return mapper


def set_camera(camera, bounds, perspective):
    centre = [(bounds[2 * a] + bounds[2 * a + 1]) / 2 for a in range(3)]
    camera.SetFocalPoint(*centre)
    camera.SetPosition(centre[0] - 26, centre[1] - 17, centre[2] + 20)
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    camera.SetParallelProjection(0 if perspective else 1)
    camera.SetParallelScale(8.5)


def render(data, mapper, prop, perspective, sphere=False):
    mapper.SetInputData(data)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.SetBackground(0, 0, 0)
    renderer.AddVolume(volume)
    if sphere:
        renderer.AddActor(sphere_actor(data.GetBounds()))
    window = offscreen_window(renderer, WIDTH, HEIGHT)
    set_camera(renderer.GetActiveCamera(), data.GetBounds(), perspective)
    renderer.ResetCameraClippingRange()
    window.Render()
    pixels = vtkFloatArray()
    window.GetRGBAPixelData(0, 0, WIDTH - 1, HEIGHT - 1, 1, pixels)
    image = vtk_to_numpy(pixels).reshape(HEIGHT, WIDTH, 4)[:, :, :3].astype(np.float64)
    window.Finalize()
    return image


def sphere_actor(bounds):
    source = vtkSphereSource()
    source.SetCenter(*[(bounds[2 * a] + bounds[2 * a + 1]) / 2 for a in range(3)])
    source.SetRadius(2.5)
    source.SetThetaResolution(48)
    source.SetPhiResolution(48)
    mapper = vtkPolyDataMapper()
    mapper.SetInputConnection(source.GetOutputPort())
    actor = vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(1.0, 1.0, 0.3)
    return actor


def psnr(a, b, mask=None):
    d = (a - b) ** 2
    mse = d[mask].mean() if mask is not None else d.mean()
    return 99.0 if mse == 0 else 10 * math.log10(1 / mse)


def main():
    failures = []

    def check(name, value, low):
        ok = value >= low
        print("%-58s PSNR %6.2f dB (needs >= %g) %s" % (name, value, low, "ok" if ok else "FAILED"))
        if not ok:
            failures.append(name)

    hex_grid = hexahedra()
    tets = tetrahedra(hex_grid)
    grid = structured_grid()
    lo, hi = tets.GetPointData().GetScalars().GetRange()
    prop = volume_property(lo, hi)
    for perspective in (False, True):
        view = "perspective" if perspective else "parallel"
        vtk_image = render(tets, bunyk_mapper(), prop, perspective)
        ours = render(tets, vtkTetcastVolumeMapper(), prop, perspective)
        print("mean RGB: VTK %.3f, tetcast %.3f" % (vtk_image.mean(), ours.mean()))
        if vtk_image.mean() < 0.02:
            failures.append("VTK's image is nearly black: the comparison would be empty")
        check("tetrahedra, %s" % view, psnr(ours, vtk_image), 30)
        ours_grid = render(grid, vtkTetcastVolumeMapper(), prop, perspective)
        vtk_grid = render(tetrahedra(grid), bunyk_mapper(), prop, perspective)
        check("structured grid (split by tetcast), %s" % view, psnr(ours_grid, vtk_grid), 30)

        # The opaque sphere inside the volume.
        vtk_sphere = render(tets, bunyk_mapper(), prop, perspective, sphere=True)
        ours_sphere = render(tets, vtkTetcastVolumeMapper(), prop, perspective, sphere=True)
        blind = vtkTetcastVolumeMapper()
        blind.IntermixIntersectingGeometryOff()
        ours_blind = render(tets, blind, prop, perspective, sphere=True)
        silhouette = np.abs(vtk_sphere - vtk_image).sum(axis=2) > 0.05
        if silhouette.sum() < 200:
            failures.append("the sphere covers only %d pixels" % silhouette.sum())
        check("sphere in the volume, %s, whole image" % view, psnr(ours_sphere, vtk_sphere), 30)
        inside = psnr(ours_sphere, vtk_sphere, silhouette)
        check("sphere in the volume, %s, inside the silhouette" % view, inside, 30)
        blind_inside = psnr(ours_blind, vtk_sphere, silhouette)
        print("%-58s PSNR %6.2f dB (must be well below the above)" % ("  without the depth buffer", blind_inside))
        if blind_inside > inside - 6:
            failures.append("%s: the depth buffer makes no difference" % view)
    if failures:
        print("FAILED: " + "; ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
