"""tetcast's VTK volume mapper for VTK's Python (ParaView's vtkmodules).

    from tetcast_vtk import vtkTetcastVolumeMapper
"""
# The OpenGL back end and VTK's volume rendering classes the mapper derives from.
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolume  # noqa: F401

from .vtkTetcast import vtkTetcastVolumeMapper  # noqa: F401
