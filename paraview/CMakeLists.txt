# The ParaView plug-in: a "tetcast volume" representation for unstructured
# and structured grids, built against the ParaView found at the top level.
# The plug-in goes to ${PROJECT_BINARY_DIR}/lib/paraview-plugins/
# TetcastRepresentation/TetcastRepresentation.so; it links the VTK module
# of vtk/ (libvtkTetcast).
# Plug-ins are loaded at run time: shared libraries.
set(BUILD_SHARED_LIBS ON)
paraview_plugin_scan(
  PLUGIN_FILES ${CMAKE_CURRENT_SOURCE_DIR}/plugin/paraview.plugin
  PROVIDES_PLUGINS tetcast_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)
paraview_plugin_build(
  PLUGINS ${tetcast_plugins}
  LIBRARY_SUBDIRECTORY paraview-plugins
  INSTALL_EXPORT TetcastParaViewPlugins
  CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast-paraview
  TARGET tetcast_paraview_plugins)
set(TETCAST_PARAVIEW_PLUGIN
    ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/paraview-plugins/TetcastRepresentation/TetcastRepresentation.so
    PARENT_SCOPE)
