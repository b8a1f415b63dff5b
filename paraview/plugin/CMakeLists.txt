paraview_add_plugin(TetcastRepresentation
  REQUIRED_ON_SERVER
  REQUIRED_ON_CLIENT
  VERSION "0.1"
  MODULES Tetcast::ParaViewRepresentation
  MODULE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/representation/vtk.module
  SERVER_MANAGER_XML tetcast_representation.xml
  XML_DOCUMENTATION OFF)
