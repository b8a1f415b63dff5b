"""Frame times of vtkTetcastVolumeMapper against VTK's Bunyk ray caster.

    xvfb-run -a /usr/bin/python3 bench/frame/vtk_mapper_bench.py DATA_DIR [SIZE [FRAMES [tetcast]]]

(PYTHONPATH must hold the build's python/ directory.) Blunt Fin (PLOT3D,
density) is read with vtkMultiBlockPLOT3DReader and split into tetrahedra
by vtkDataSetTriangleFilter; both mappers get those tets, the same volume
property and the same render window (SIZE x SIZE, default 1024) and camera.
Each mapper renders one frame first (its preparation), then FRAMES frames
(default 5) turning the camera by 1 degree between them; the median
wall-clock time of window.Render() is printed, with tetcast's own split of
the time (ray casting, whole Render()). Both use all cores: VTK's ray caster
its vtkMultiThreader threads, tetcast its TBB pool. Orthographic and
perspective cameras, for both; with the last argument `tetcast`, tetcast
alone, orthographic and perspective alternating three times (the ratio of
the two under a varying machine load).
"""
import statistics
import sys
import time

from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
from vtkmodules.vtkIOParallel import vtkMultiBlockPLOT3DReader
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderWindow, vtkRenderer, vtkVolume, \
    vtkVolumeProperty
from vtkmodules.vtkRenderingVolume import vtkUnstructuredGridBunykRayCastFunction, \
    vtkUnstructuredGridLinearRayIntegrator, vtkUnstructuredGridVolumeRayCastMapper

from tetcast_vtk import vtkTetcastVolumeMapper


def blunt_fin(data_dir):
    reader = vtkMultiBlockPLOT3DReader()
    reader.SetXYZFileName(data_dir + "/bluntfin/bluntfinxyz.bin")
    reader.SetQFileName(data_dir + "/bluntfin/bluntfinq.bin")
    reader.SetBinaryFile(1)
    reader.SetByteOrderToBigEndian()
    reader.SetMultiGrid(0)
    reader.SetHasByteCount(0)
    reader.SetIBlanking(0)
    reader.SetScalarFunctionNumber(100)  # density
    reader.Update()
    grid = reader.GetOutput().GetBlock(0)
    split = vtkDataSetTriangleFilter()
    split.SetInputData(grid)
    split.Update()
    return split.GetOutput()


def volume_property(lo, hi):
    color = vtkColorTransferFunction()
    opacity = vtkPiecewiseFunction()
    for t, r, g, b, a in ((0, 0.1, 0.2, 0.9, 0.0), (0.3, 0.2, 0.9, 0.3, 0.3), (1, 0.9, 0.2, 0.1, 0.8)):
        color.AddRGBPoint(lo + t * (hi - lo), r, g, b)
        opacity.AddPoint(lo + t * (hi - lo), a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    return prop


def frame_times(tets, mapper, prop, size, frames, perspective):
    mapper.SetInputData(tets)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(size, size)
    window.AddRenderer(renderer)
    camera = renderer.GetActiveCamera()
    camera.SetParallelProjection(0 if perspective else 1)
    renderer.ResetCamera()
    camera.Azimuth(30)
    camera.Elevation(20)
    camera.Zoom(1.3)
    renderer.ResetCameraClippingRange()
    start = time.perf_counter()
    window.Render()
    first = time.perf_counter() - start
    times = []
    for _ in range(frames):
        camera.Azimuth(1)
        renderer.ResetCameraClippingRange()
        start = time.perf_counter()
        window.Render()
        times.append(time.perf_counter() - start)
    window.Finalize()
    return first, statistics.median(times)


def main():
    data_dir = sys.argv[1]
    size = int(sys.argv[2]) if len(sys.argv) > 2 else 1024
    frames = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    only_tetcast = len(sys.argv) > 4 and sys.argv[4] == "tetcast"
    tets = blunt_fin(data_dir)
    lo, hi = tets.GetPointData().GetScalars().GetRange()
    prop = volume_property(lo, hi)
    print("Blunt Fin, %d tets, %dx%d, median of %d frames" % (tets.GetNumberOfCells(), size, size, frames))
    results = {}
    if only_tetcast:
        ratios = []
        for _ in range(3):
            pair = []
            for perspective in (False, True):
                ours = vtkTetcastVolumeMapper()
                first, median = frame_times(tets, ours, prop, size, frames, perspective)
                pair.append(median)
                print("%-13s tetcast frame %7.3f s (ray casting %.3f s, %d pixels in the mesh)"
                      % ("perspective" if perspective else "orthographic", median, ours.GetLastRayCastSeconds(),
                         ours.GetLastActivePixels()))
            ratios.append(pair[1] / pair[0])
        print("tetcast perspective / orthographic: %s" % ", ".join("%.2f" % r for r in ratios))
        return
    for perspective in (False, True):
        view = "perspective" if perspective else "orthographic"
        ours = vtkTetcastVolumeMapper()
        first, median = frame_times(tets, ours, prop, size, frames, perspective)
        results[("tetcast", view)] = median
        print("%-13s tetcast  first frame %7.3f s, frame %7.3f s (ray casting %.3f s, Render() %.3f s, "
              "%d pixels in the mesh)" % (view, first, median, ours.GetLastRayCastSeconds(),
                                          ours.GetLastFrameSeconds(), ours.GetLastActivePixels()))
        bunyk = vtkUnstructuredGridVolumeRayCastMapper()
        bunyk.SetRayCastFunction(vtkUnstructuredGridBunykRayCastFunction())
        bunyk.SetRayIntegrator(vtkUnstructuredGridLinearRayIntegrator())
        bunyk.SetAutoAdjustSampleDistances(0)
        bunyk.SetImageSampleDistance(1.0)
        first, median = frame_times(tets, bunyk, prop, size, frames, perspective)
        results[("vtk", view)] = median
        print("%-13s VTK      first frame %7.3f s, frame %7.3f s (%d threads)"
              % (view, first, median, bunyk.GetNumberOfThreads()))
    for view in ("orthographic", "perspective"):
        print("%-13s VTK / tetcast: %.1fx" % (view, results[("vtk", view)] / results[("tetcast", view)]))
    print("tetcast perspective / orthographic: %.2f"
          % (results[("tetcast", "perspective")] / results[("tetcast", "orthographic")]))


if __name__ == "__main__":
    main()
