"""The tests' windows: off screen, one renderer, no multisampling (so that
images compare pixel by pixel), as every script here renders."""
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the OpenGL window)
from vtkmodules.vtkRenderingCore import vtkRenderWindow


def offscreen_window(renderer, width, height):
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(width, height)
    window.AddRenderer(renderer)
    return window
