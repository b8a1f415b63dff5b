"""VTK's side of the comparison with VTK's own Bunyk ray caster.

Two commands, both run with Debian's python3 and VTK's modules:

  bunyk_render.py make KIND OUT.vtk
      writes a test mesh with VTK's legacy writer: KIND is hex (deformed
      hexahedra), mixed (hexahedra, wedges, pyramids, tetrahedra),
      structured (a curvilinear structured grid) or tets (the hexahedra
      as vtkDataSetTriangleFilter splits them); point scalar "pressure".

  bunyk_render.py render IN.vtk OUT.raw W H cx,cy,cz vx,vy,vz ux,uy,uz SCALE UNIT TF
      tetrahedralises IN.vtk with vtkDataSetTriangleFilter, renders it with
      vtkUnstructuredGridVolumeRayCastMapper (the Bunyk ray cast function,
      linear integrator) through an orthographic camera at centre c looking
      along v with up u and parallel scale SCALE, and writes W*H*4 float32
      RGBA values, rows from the top. TF is "value r g b a;..." with the
      attenuation per unit distance UNIT.
"""
import math
import sys

from vtkmodules.vtkCommonCore import vtkPoints, vtkFloatArray
from vtkmodules.vtkCommonDataModel import (vtkUnstructuredGrid, vtkStructuredGrid, vtkPiecewiseFunction,
                                           VTK_HEXAHEDRON, VTK_WEDGE, VTK_PYRAMID, VTK_TETRA)
from vtkmodules.vtkIOLegacy import vtkDataSetReader, vtkDataSetWriter
from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter


def field(x, y, z):
    return math.sin(1.1 * x + 0.3) + math.cos(0.9 * y - 0.4 * z) + 0.2 * x * z


def grid_points(ni, nj, nk, jitter):
    pts = []
    for k in range(nk):
        for j in range(nj):
            for i in range(ni):
                # A smooth deformation keeps the cells convex.
                x = i + jitter * math.sin(1.3 * j + 0.7 * k)
                y = j + jitter * math.sin(0.9 * i + 1.1 * k)
                z = k + 0.5 * jitter * math.sin(0.8 * i + 0.6 * j)
                pts.append((x, y, z))
    return pts


def make(kind, out):
    if kind == "tets":
        make("hex", out)
        reader = vtkDataSetReader()
        reader.SetFileName(out)
        reader.Update()
        tets = vtkDataSetTriangleFilter()
        tets.SetInputData(reader.GetOutput())
        tets.Update()
        write(tets.GetOutput(), out)
        return
    ni, nj, nk = 9, 7, 6
    pts = grid_points(ni, nj, nk, 0.25)
    idx = lambda i, j, k: i + ni * (j + nj * k)
    points = vtkPoints()
    for p in pts:
        points.InsertNextPoint(*p)
    if kind == "structured":
        data = vtkStructuredGrid()
        data.SetDimensions(ni, nj, nk)
        data.SetPoints(points)
    else:
        data = vtkUnstructuredGrid()
        data.SetPoints(points)
        for k in range(nk - 1):
            for j in range(nj - 1):
                for i in range(ni - 1):
                    h = [idx(i, j, k), idx(i + 1, j, k), idx(i + 1, j + 1, k), idx(i, j + 1, k),
                         idx(i, j, k + 1), idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1), idx(i, j + 1, k + 1)]
                    if kind == "mixed" and (i + 2 * j) % 3 == 1:  # two wedges, stacked in columns
                        data.InsertNextCell(VTK_WEDGE, 6, [h[0], h[1], h[2], h[4], h[5], h[6]])
                        data.InsertNextCell(VTK_WEDGE, 6, [h[0], h[2], h[3], h[4], h[6], h[7]])
                    else:
                        data.InsertNextCell(VTK_HEXAHEDRON, 8, h)
        if kind == "mixed":  # pyramids on top of the hexahedra, tetrahedra on the wedges
            def apex_over(face):
                c = [sum(pts[q][a] for q in face) / len(face) for a in range(3)]
                pts.append((c[0], c[1], c[2] + 0.6))
                return points.InsertNextPoint(*pts[-1])
            for j in range(nj - 1):
                for i in range(ni - 1):
                    top = [idx(i, j, nk - 1), idx(i + 1, j, nk - 1), idx(i + 1, j + 1, nk - 1), idx(i, j + 1, nk - 1)]
                    if (i + 2 * j) % 3 == 1:
                        for tri in ([top[0], top[1], top[2]], [top[0], top[2], top[3]]):
                            data.InsertNextCell(VTK_TETRA, 4, tri + [apex_over(tri)])
                    elif (i + 2 * j) % 3 == 0:
                        data.InsertNextCell(VTK_PYRAMID, 5, top + [apex_over(top)])
    values = vtkFloatArray()
    values.SetName("pressure")  # not "field": VTK's structured grid reader takes it for a FIELD section
    for p in pts:
        values.InsertNextValue(field(*p))
    data.GetPointData().SetScalars(values)
    write(data, out)


def write(data, out):
    writer = vtkDataSetWriter()
    writer.SetInputData(data)
    writer.SetFileName(out)
    writer.SetFileTypeToBinary()
    if not writer.Write():
        sys.exit("cannot write " + out)


def render(path, out, w, h, centre, view, up, scale, unit, tf):
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the OpenGL back end)
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
    from vtkmodules.vtkRenderingCore import vtkRenderWindow, vtkRenderer, vtkVolume, vtkVolumeProperty, \
        vtkColorTransferFunction
    from vtkmodules.vtkRenderingVolume import (vtkUnstructuredGridVolumeRayCastMapper,
                                               vtkUnstructuredGridBunykRayCastFunction,
                                               vtkUnstructuredGridLinearRayIntegrator)
    reader = vtkDataSetReader()
    reader.SetFileName(path)
    reader.Update()
    tets = vtkDataSetTriangleFilter()
    tets.SetInputData(reader.GetOutput())
    tets.Update()
    color = vtkColorTransferFunction()
    opacity = vtkPiecewiseFunction()
    for point in tf.split(";"):
        v, r, g, b, a = map(float, point.split())
        color.AddRGBPoint(v, r, g, b)
        opacity.AddPoint(v, a)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(unit)
    prop.SetInterpolationTypeToLinear()
    mapper = vtkUnstructuredGridVolumeRayCastMapper()
    mapper.SetInputData(tets.GetOutput())
    mapper.SetRayCastFunction(vtkUnstructuredGridBunykRayCastFunction())
    mapper.SetRayIntegrator(vtkUnstructuredGridLinearRayIntegrator())
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetImageSampleDistance(1.0)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    renderer.SetBackground(0, 0, 0)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(w, h)
    window.AddRenderer(renderer)
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOn()
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*[centre[a] - 4 * scale * view[a] for a in range(3)])
    camera.SetViewUp(*up)
    camera.SetParallelScale(scale)
    renderer.ResetCameraClippingRange()
    window.Render()
    from vtkmodules.vtkCommonCore import vtkFloatArray as FloatArray
    pixels = FloatArray()
    window.GetRGBAPixelData(0, 0, w - 1, h - 1, 0, pixels)
    import struct
    with open(out, "wb") as f:
        for j in range(h - 1, -1, -1):  # VTK's rows start at the bottom
            row = [pixels.GetValue(4 * (j * w + i) + c) for i in range(w) for c in range(4)]
            f.write(struct.pack("%df" % len(row), *row))


def triple(s):
    return [float(v) for v in s.split(",")]


if __name__ == "__main__":
    if sys.argv[1] == "make":
        make(sys.argv[2], sys.argv[3])
    else:
        a = sys.argv[2:]
        render(a[0], a[1], int(a[2]), int(a[3]), triple(a[4]), triple(a[5]), triple(a[6]), float(a[7]),
               float(a[8]), a[9])
