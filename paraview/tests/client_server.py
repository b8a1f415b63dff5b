"""pvpython connected to a pvserver, the plug-in loaded as the docs say.

    pvpython client_server.py PLUGIN DATA OUT.png PORT [server-only]

Connects to the pvserver on localhost:PORT, loads the plug-in on the client
(remote=False) and on the server (remote=True), shows DATA (SPX) as a tetcast
volume, renders on the server (remote rendering forced) and saves OUT.png;
exits 1 when the image is blank. With `server-only`, loads it on the server
alone (what the docs warn against), to show what ParaView does then.
"""
import sys

from paraview.simple import (ColorBy, Connect, Delete, Disconnect, GetActiveViewOrCreate, LoadPlugin, OpenDataFile,
                             Render, SaveScreenshot, Show)
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

plugin, data, out, port = sys.argv[1:5]
server_only = len(sys.argv) > 5 and sys.argv[5] == "server-only"
Connect("localhost", int(port))
if not server_only:
    LoadPlugin(plugin, remote=False, ns=globals())
LoadPlugin(plugin, remote=True, ns=globals())
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [300, 240]
view.OrientationAxesVisibility = 0
if hasattr(view, "UseColorPaletteForBackground"):
    view.UseColorPaletteForBackground = 0
view.Background = [0, 0, 0]
view.RemoteRenderThreshold = 0  # render on the server
reader = OpenDataFile(data)
display = Show(reader, view)
display.Representation = "tetcast volume"
ColorBy(display, ("POINTS", "scalars"))
display.TetcastScalarOpacityUnitDistance = 0.5
view.ResetCamera()
Render(view)
SaveScreenshot(out, view, ImageResolution=[300, 240], TransparentBackground=0)
png = vtkPNGReader()
png.SetFileName(out)
png.Update()
rgb = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())[:, :3] / 255.0
print("client-server: mean RGB %.4f" % rgb.mean())
# The view is deleted before the connection closes: left to the exit, its
# window's context went away first (GLXBadContext, exit status 1).
Delete(view)
Disconnect()
sys.exit(0 if rgb.mean() > 0.01 else 1)
