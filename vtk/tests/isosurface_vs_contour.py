"""The mapper's isosurface against VTK's own: vtkContourFilter and an opaque
vtkPolyDataMapper in the same window, with the same camera.

The field is the distance |x| on a cube of tets (image data split by
vtkDataSetTriangleFilter); the isosurface at 0.7 is a sphere. Both
renderers draw the same surface, the zero set of the field linear in each
tet: marching tetrahedra puts it on the tets' edges, tetcast finds it on
each ray as the root of the linear scalar. So silhouettes and depths agree
up to rasterisation at the rim and rounding, not only within the mesh's
chordal error. Compared, as PSNR (both must reach 30 dB):

- silhouette: the covered masks of the two images (unlit white on black);
- depth: the eye distance from VTK's z-buffer of the contour, against the
  depth image of tetcast's Python module for the same camera
  (``depth_opacity``: the first surface's depth), over the pixels both
  cover, with the sphere's diameter as the peak.

The same surface drawn by the composite blend with IsosurfacesWithVolume
(the volume transparent) must give the contour's silhouette too, and
nothing with the switch off.

Perspective and parallel cameras, the camera outside the mesh. Run with
ParaView's VTK under xvfb-run.
"""
import math
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
from vtkmodules.vtkFiltersCore import vtkContourFilter
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkActor, vtkColorTransferFunction, vtkPolyDataMapper, \
    vtkRenderer, vtkVolume, vtkVolumeProperty, vtkWindowToImageFilter
from vtkmodules.vtkRenderingVolume import vtkVolumeMapper

import tetcast
from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

N = 25  # points per side on [-1, 1]
RADIUS = 0.7
SIZE = 160
NEAR, FAR = 1.0, 6.0


def distance_grid():
    image = vtkImageData()
    image.SetDimensions(N, N, N)
    image.SetOrigin(-1, -1, -1)
    image.SetSpacing(2 / (N - 1), 2 / (N - 1), 2 / (N - 1))
    axis = np.linspace(-1, 1, N)
    z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")  # x fastest
    values = numpy_to_vtk(np.sqrt(x * x + y * y + z * z).ravel(), deep=True)
    values.SetName("distance")
    image.GetPointData().SetScalars(values)
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(image)
    tets.Update()
    return tets.GetOutput()


def set_camera(renderer, parallel):
    camera = renderer.GetActiveCamera()
    camera.SetPosition(2.2, -1.6, 1.3)
    camera.SetFocalPoint(0, 0, 0)
    camera.SetViewUp(0, 0, 1)
    camera.SetViewAngle(30)
    camera.SetParallelProjection(parallel)
    camera.SetParallelScale(0.9)
    camera.SetClippingRange(NEAR, FAR)


def grab(window, zbuffer=False):
    capture = vtkWindowToImageFilter()
    capture.SetInput(window)
    capture.ReadFrontBufferOff()
    if zbuffer:
        capture.SetInputBufferTypeToZBuffer()
    capture.Update()
    values = vtk_to_numpy(capture.GetOutput().GetPointData().GetScalars())
    values = values.reshape(SIZE, SIZE, -1)[::-1]  # rows from the top
    return values[..., 0].astype(float) if zbuffer else values[..., :3].astype(float) / 255


def vtk_images(grid, parallel):
    """The contour's image and z-buffer, then the mapper's image, in one window."""
    renderer = vtkRenderer()
    window = offscreen_window(renderer, SIZE, SIZE)

    contour = vtkContourFilter()
    contour.SetInputData(grid)
    contour.SetValue(0, RADIUS)
    surface_mapper = vtkPolyDataMapper()
    surface_mapper.SetInputConnection(contour.GetOutputPort())
    surface_mapper.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(surface_mapper)
    actor.GetProperty().LightingOff()
    actor.GetProperty().SetColor(1, 1, 1)
    renderer.AddActor(actor)
    set_camera(renderer, parallel)
    window.Render()
    contour_rgb, contour_z = grab(window), grab(window, zbuffer=True)

    renderer.RemoveActor(actor)
    color = vtkColorTransferFunction()
    color.AddRGBPoint(0, 1, 1, 1)
    color.AddRGBPoint(2, 1, 1, 1)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(0, 0)
    opacity.AddPoint(2, 0)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.GetIsoSurfaceValues().SetValue(0, RADIUS)
    mapper = vtkTetcastVolumeMapper()
    mapper.SetBlendMode(vtkVolumeMapper.ISOSURFACE_BLEND)
    mapper.SetInputData(grid)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer.AddVolume(volume)
    set_camera(renderer, parallel)
    window.Render()
    tetcast_rgb = grab(window)
    # The composite blend: the surface only with the switch on.
    mapper.SetBlendMode(vtkVolumeMapper.COMPOSITE_BLEND)
    window.Render()
    composite_off_rgb = grab(window)
    mapper.IsosurfacesWithVolumeOn()
    window.Render()
    composite_on_rgb = grab(window)
    window.Finalize()
    return contour_rgb, contour_z, tetcast_rgb, composite_off_rgb, composite_on_rgb


def eye_distance(window_depth, parallel):
    """Distance along the view axis of a window depth in [0, 1] (VTK's projection)."""
    ndc = 2 * window_depth - 1
    if parallel:
        return NEAR + (ndc + 1) / 2 * (FAR - NEAR)
    return 2 * NEAR * FAR / ((FAR + NEAR) - ndc * (FAR - NEAR))


def psnr(mse, peak=1.0):
    return math.inf if mse == 0 else 10 * math.log10(peak * peak / mse)


def compare(grid, mesh, parallel):
    label = "parallel" if parallel else "perspective"
    contour_rgb, contour_z, tetcast_rgb, composite_off_rgb, composite_on_rgb = vtk_images(grid, parallel)
    contour_mask = contour_rgb.mean(axis=2) > 0.5
    tetcast_mask = tetcast_rgb.mean(axis=2) > 0.5
    silhouette = psnr(np.mean((contour_mask != tetcast_mask).astype(float)))
    in_volume_mask = composite_on_rgb.mean(axis=2) > 0.5
    in_volume = psnr(np.mean((contour_mask != in_volume_mask).astype(float)))
    switched_off = int((composite_off_rgb.mean(axis=2) > 0.5).sum())

    result = tetcast.render(mesh, size=SIZE, position=(2.2, -1.6, 1.3), focal_point=(0, 0, 0),
                            view_up=(0, 0, 1), view_angle=30, clipping_range=(NEAR, FAR),
                            parallel_scale=0.9 if parallel else None, blend="isosurface",
                            iso=[RADIUS], depth_opacity=0.5)
    both = contour_mask & (result.depth < 1)
    difference = eye_distance(result.depth[both].astype(float), parallel) - eye_distance(contour_z[both], parallel)
    depth = psnr(float(np.mean(difference ** 2)), peak=2 * RADIUS)
    covered = int(contour_mask.sum())
    ok = silhouette >= 30 and depth >= 30 and covered > 0.2 * SIZE * SIZE and both.sum() > 0.95 * covered
    ok = ok and in_volume >= 30 and switched_off == 0
    print(f"{label}: {covered} pixels covered by the contour, {int(tetcast_mask.sum())} by the mapper, "
          f"silhouette {silhouette:.1f} dB ({int((contour_mask != tetcast_mask).sum())} pixels differ), "
          f"depth {depth:.1f} dB (largest difference {float(np.abs(difference).max()):.2e} world units); "
          f"composite blend with the surfaces in the volume: silhouette {in_volume:.1f} dB, "
          f"{switched_off} pixels covered with the switch off{'' if ok else '  FAILED'}")
    return ok


def main():
    grid = distance_grid()
    mesh = tetcast.Mesh.from_vtk(grid)
    results = [compare(grid, mesh, parallel) for parallel in (False, True)]
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
