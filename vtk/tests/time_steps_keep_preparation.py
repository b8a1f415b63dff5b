"""vtkTetcastVolumeMapper keeps its preparation while only the values change.

One window renders a tetrahedral grid; then
  1. the point array gets new values (the array modified in place),
  2. the data set gets a new point array (another step's),
  3. a new data set object with copies of the same points and cells and
     other values (what a reader's next step brings),
  4. the points move,
and after each, the image must equal that of a fresh mapper given the same
data (prepared from scratch), and the mapper must have prepared again only
for 4 (GetLastPrepareSeconds changes only when it prepares; its log says
which). Run under xvfb-run with the build's python/ directory on PYTHONPATH.
"""
import math
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction, vtkUnstructuredGrid
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkVolume, \
    vtkVolumeProperty

from tetcast_vtk import vtkTetcastVolumeMapper
from offscreen import offscreen_window

W, H = 96, 80


def tet_grid():
    image = vtkImageData()
    image.SetDimensions(9, 8, 7)
    image.SetSpacing(1.0, 0.9, 0.8)
    split = vtkDataSetTriangleFilter()
    split.SetInputData(image)
    split.Update()
    grid = vtkUnstructuredGrid()
    grid.DeepCopy(split.GetOutput())
    return grid


def values(grid, t):
    p = vtk_to_numpy(grid.GetPoints().GetData())
    v = np.sin(0.8 * p[:, 0] + t) * np.cos(0.5 * p[:, 1]) + 0.2 * p[:, 2] * (1 + t)
    a = numpy_to_vtk(np.ascontiguousarray(v), deep=1)
    a.SetName("f")
    return a


def volume_property():
    colors = vtkColorTransferFunction()
    colors.AddRGBPoint(-1.5, 0, 0, 1)
    colors.AddRGBPoint(2.5, 1, 0.5, 0)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(-1.5, 0.05)
    opacity.AddPoint(2.5, 0.6)
    prop = vtkVolumeProperty()
    prop.SetColor(colors)
    prop.SetScalarOpacity(opacity)
    return prop


class View:
    def __init__(self, data):
        self.mapper = vtkTetcastVolumeMapper()
        self.mapper.SetInputData(data)
        volume = vtkVolume()
        volume.SetMapper(self.mapper)
        volume.SetProperty(volume_property())
        self.renderer = vtkRenderer()
        self.renderer.AddVolume(volume)
        self.window = offscreen_window(self.renderer, W, H)
        camera = self.renderer.GetActiveCamera()
        camera.SetPosition(-12, -9, 14)
        camera.SetFocalPoint(4, 3.2, 2.4)
        camera.SetViewUp(0, 0, 1)

    def image(self):
        self.renderer.ResetCameraClippingRange()
        self.window.Render()
        pixels = vtkFloatArray()
        self.window.GetRGBAPixelData(0, 0, W - 1, H - 1, 1, pixels)
        return vtk_to_numpy(pixels).reshape(H, W, 4).copy()


def fresh_image(data):
    view = View(data)
    image = view.image()
    view.window.Finalize()
    return image


def main():
    grid = tet_grid()
    grid.GetPointData().SetScalars(values(grid, 0.0))
    view = View(grid)
    view.image()
    prepared = view.mapper.GetLastPrepareSeconds()
    failures = []

    def check(what, data, expect_prepare):
        nonlocal prepared
        image = view.image()
        again = view.mapper.GetLastPrepareSeconds() != prepared
        prepared = view.mapper.GetLastPrepareSeconds()
        same = np.array_equal(image, fresh_image(data))
        print("%-40s prepared again: %-5s same image as a fresh mapper: %s" % (what, again, same))
        if again != expect_prepare or not same:
            failures.append(what)

    # 1. Values changed in place.
    a = grid.GetPointData().GetScalars()
    new = vtk_to_numpy(values(grid, 0.7))
    for i in range(a.GetNumberOfTuples()):
        a.SetValue(i, new[i])
    a.Modified()
    check("values modified in place", grid, False)
    # 2. Another step's array.
    grid.GetPointData().SetScalars(values(grid, 1.4))
    check("a new point array", grid, False)
    # 3. A new data set: copies of the points and cells, new values.
    step = vtkUnstructuredGrid()
    step.DeepCopy(grid)
    step.GetPointData().SetScalars(values(step, 2.1))
    view.mapper.SetInputData(step)
    check("a new data set, same geometry", step, False)
    # 4. The points move.
    moved = vtkUnstructuredGrid()
    moved.DeepCopy(step)
    pts = moved.GetPoints()
    for i in range(pts.GetNumberOfPoints()):
        x, y, z = pts.GetPoint(i)
        pts.SetPoint(i, x + 0.05 * math.sin(y), y, z)
    pts.Modified()
    view.mapper.SetInputData(moved)
    check("moved points", moved, True)
    view.window.Finalize()
    if failures:
        print("FAILED: " + ", ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
