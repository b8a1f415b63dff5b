"""Shows a data file as a tetcast volume in pvbatch and saves a screenshot.

    pvbatch pvbatch_tetcast.py PLUGIN DATA ARRAY OUT.png [WIDTH HEIGHT [FRAMES [parallel]]]
    mpirun -np N pvbatch pvbatch_tetcast.py ...

Loads the plug-in, opens DATA with ParaView's reader (a PLOT3D grid
NAMExyz.bin with its solution NAMEq.bin beside it), colours it by the point
array ARRAY (Cool to Warm, a linear opacity ramp, a fixed unit distance), sets
a perspective camera (or with `parallel` an orthographic one) fixed
relative to the data's bounds, and saves the view
as OUT.png over a black background. With FRAMES > 0 it also renders that
many frames, turning the camera by 2 degrees between them, and prints
"frame_seconds MEAN" (wall-clock time of one Render()).
"""
import sys
import time

from paraview.simple import (ColorBy, GetColorTransferFunction, GetOpacityTransferFunction, LoadPlugin,
                             OpenDataFile, Render, SaveScreenshot, Show, CreateView)

plugin, data, array, out = sys.argv[1:5]
width = int(sys.argv[5]) if len(sys.argv) > 5 else 400
height = int(sys.argv[6]) if len(sys.argv) > 6 else 300
frames = int(sys.argv[7]) if len(sys.argv) > 7 else 0
parallel = len(sys.argv) > 8 and sys.argv[8] == "parallel"

# On the server side: in pvbatch that is every rank.
LoadPlugin(plugin, remote=True, ns=globals())

view = CreateView("RenderView")
view.ViewSize = [width, height]
view.OrientationAxesVisibility = 0
if hasattr(view, "UseColorPaletteForBackground"):
    view.UseColorPaletteForBackground = 0
view.Background = [0, 0, 0]

if data.endswith("xyz.bin"):
    # A PLOT3D grid with its solution beside it (xyz.bin, q.bin), as the
    # Blunt Fin and Combustion files are: big-endian, one grid, no blanking.
    from paraview.simple import PLOT3DReader
    reader = PLOT3DReader(FileName=data, QFileName=[data[:-len("xyz.bin")] + "q.bin"])
    reader.AutoDetectFormat = 0
    reader.BinaryFile = 1
    reader.MultiGrid = 0
    reader.HasByteCount = 0
    reader.IBlanking = 0
    reader.ByteOrder = "BigEndian"
else:
    reader = OpenDataFile(data)
reader.UpdatePipeline()
display = Show(reader, view)
display.Representation = "tetcast volume"
ColorBy(display, ("POINTS", array))
info = reader.PointData[array]
lo, hi = info.GetRange(0)
lut = GetColorTransferFunction(array)
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(lo, hi)
opacity = GetOpacityTransferFunction(array)
opacity.Points = [lo, 0.0, 0.5, 0.0, hi, 0.6, 0.5, 0.0]
opacity.RescaleTransferFunction(lo, hi)

bounds = reader.GetDataInformation().GetBounds()
centre = [(bounds[2 * a] + bounds[2 * a + 1]) / 2 for a in range(3)]
size = max(bounds[2 * a + 1] - bounds[2 * a] for a in range(3))
display.ScalarOpacityUnitDistance = size / 20
camera = view.GetActiveCamera()
camera.SetFocalPoint(*centre)
camera.SetPosition(centre[0] + 1.3 * size, centre[1] - 1.1 * size, centre[2] + 0.9 * size)
camera.SetViewUp(0, 0, 1)
camera.SetViewAngle(30)
camera.SetParallelProjection(1 if parallel else 0)
camera.SetParallelScale(0.6 * size)
view.CameraParallelProjection = 1 if parallel else 0
view.CenterOfRotation = centre
Render(view)
SaveScreenshot(out, view, ImageResolution=[width, height], TransparentBackground=0)

if frames > 0:
    Render(view)  # the first frame prepares the mesh
    start = time.perf_counter()
    for _ in range(frames):
        camera.Azimuth(2)
        Render(view)
    print("frame_seconds %.4f" % ((time.perf_counter() - start) / frames))
