"""Isosurfaces with the volume: tetcast against the way VTK and ParaView
offer it today, a Contour filter's surfaces drawn with the volume by the
Projected tetra mapper (ParaView's default for unstructured grids).

    xvfb-run -a /usr/bin/python3 bench/frame/iso_with_volume_bench.py DATA_DIR [SIZE [FRAMES]]

(PYTHONPATH must hold the build's python/ directory.) Blunt Fin split into
tets as in vtk_mapper_bench.py, three isovalues at a quarter, half and
three quarters of the density's range. VTK: vtkContourFilter (its time
printed apart: ParaView re-runs it only when the values change) and an
opaque vtkPolyDataMapper beside a vtkProjectedTetrahedraMapper in one
window, SIZE x SIZE (default 1024); median of FRAMES frames (default 5),
the camera turned by 1 degree between them. tetcast: the Python module's
render() with iso= and the same volume property's transfer function, the
same size and frames, all cores; and its composite frame alone.
"""
import statistics
import sys
import time

import numpy as np
from vtkmodules.vtkFiltersCore import vtkContourFilter
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkRenderWindow, vtkRenderer, vtkVolume
from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkOpenGLProjectedTetrahedraMapper

import tetcast
from vtk_mapper_bench import blunt_fin, volume_property


def vtk_frames(tets, values, prop, size, frames):
    start = time.perf_counter()
    contour = vtkContourFilter()
    contour.SetInputData(tets)
    for k, v in enumerate(values):
        contour.SetValue(k, v)
    contour.Update()
    contour_s = time.perf_counter() - start
    surfaces = vtkPolyDataMapper()
    surfaces.SetInputData(contour.GetOutput())
    surfaces.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(surfaces)
    mapper = vtkOpenGLProjectedTetrahedraMapper()
    mapper.SetInputData(tets)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.AddActor(actor)
    renderer.AddVolume(volume)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(size, size)
    window.AddRenderer(renderer)
    camera = renderer.GetActiveCamera()
    renderer.ResetCamera()
    camera.Azimuth(30)
    camera.Elevation(20)
    renderer.ResetCameraClippingRange()
    window.Render()
    times = []
    for _ in range(frames):
        camera.Azimuth(1)
        renderer.ResetCameraClippingRange()
        start = time.perf_counter()
        window.Render()
        times.append(time.perf_counter() - start)
    window.Finalize()
    return contour_s, statistics.median(times), contour.GetOutput().GetNumberOfCells()


def tetcast_frames(mesh, tf, scalar_range, values, size, frames):
    times = []
    for k in range(frames + 1):
        angle = np.radians(30 + k)
        view_dir = (-np.cos(angle), -np.sin(angle), -0.35)
        start = time.perf_counter()
        tetcast.render(mesh, view_dir=view_dir, size=size, tf=tf, scalar_range=scalar_range, unit_distance=1,
                       iso=values or None)
        if k:
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    data_dir = sys.argv[1]
    size = int(sys.argv[2]) if len(sys.argv) > 2 else 1024
    frames = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    tets = blunt_fin(data_dir)
    lo, hi = tets.GetPointData().GetScalars().GetRange()
    values = [lo + (hi - lo) * k / 4 for k in (1, 2, 3)]
    prop = volume_property(lo, hi)
    print("Blunt Fin, %d tets, %dx%d, isovalues %s, median of %d frames"
          % (tets.GetNumberOfCells(), size, size, ", ".join("%.3f" % v for v in values), frames))
    contour_s, vtk_s, triangles = vtk_frames(tets, values, prop, size, frames)
    print("VTK/ParaView: Contour filter %.3f s (%d triangles, once per value change); "
          "surfaces + Projected tetra frame %.3f s" % (contour_s, triangles, vtk_s))
    mesh = tetcast.Mesh.from_vtk(tets)
    # The volume property's control points as tetcast's (s in [0, 255]
    # over the data range, r, g, b, attenuation per unit distance 1).
    color, opacity = prop.GetRGBTransferFunction(), prop.GetScalarOpacity()
    points = [lo + t * (hi - lo) for t in (0, 0.3, 1)]
    tf = [(255 * (v - lo) / (hi - lo), *color.GetColor(v), opacity.GetValue(v)) for v in points]
    with_iso = tetcast_frames(mesh, tf, (lo, hi), values, size, frames)
    alone = tetcast_frames(mesh, tf, (lo, hi), [], size, frames)
    print("tetcast: volume with the 3 isosurfaces %.3f s, the volume alone %.3f s (ratio %.2f)"
          % (with_iso, alone, with_iso / alone))
    print("VTK/ParaView / tetcast per frame: %.1f" % (vtk_s / with_iso))


if __name__ == "__main__":
    main()
