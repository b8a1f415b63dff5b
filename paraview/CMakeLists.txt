# The ParaView plug-in: a "tetcast volume" representation for unstructured,
# structured and rectilinear grids and image data, built against the
# ParaView found at the top level.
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
set(TETCAST_PARAVIEW_PLUGIN_FILE
    ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/paraview-plugins/TetcastRepresentation/TetcastRepresentation.so)

if(TETCAST_BUILD_TESTS)
  # One rank against two under MPI (IceT's ordered compositing).
  add_test(NAME paraview_pvbatch_one_vs_two_ranks
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/pvbatch_serial_vs_mpi.sh
            ${TETCAST_PARAVIEW_PLUGIN_FILE} ${CMAKE_CURRENT_SOURCE_DIR}/tests
            ${CMAKE_CURRENT_BINARY_DIR}/test_output)
  set_tests_properties(paraview_pvbatch_one_vs_two_ranks PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200
                       RESOURCE_LOCK x_display)
  # pvpython against a pvserver, the plug-in loaded on both sides.
  add_test(NAME paraview_client_server
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/client_server.sh
            ${TETCAST_PARAVIEW_PLUGIN_FILE} ${CMAKE_CURRENT_SOURCE_DIR}/tests
            ${CMAKE_CURRENT_BINARY_DIR}/test_output/client_server)
  set_tests_properties(paraview_client_server PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                       RESOURCE_LOCK x_display)
  # Against ParaView's own views: vector components, the opacity convention
  # of its Volume (Projected tetra), the Shade checkbox, image data and
  # rectilinear grids, the Isosurface blend against its Contour filter.
  foreach(check vectors opacity shade structured isosurface)
    add_test(NAME paraview_pvbatch_${check}
      COMMAND bash ${PROJECT_SOURCE_DIR}/vtk/tests/xvfb_retry.sh pvbatch
              ${CMAKE_CURRENT_SOURCE_DIR}/tests/pvbatch_fidelity.py ${TETCAST_PARAVIEW_PLUGIN_FILE}
              ${PROJECT_SOURCE_DIR}/../shared/data ${CMAKE_CURRENT_BINARY_DIR}/test_output/${check} ${check})
    set_tests_properties(paraview_pvbatch_${check} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                         RESOURCE_LOCK x_display)
  endforeach()
  # ParaView's animation over a .pvd: one preparation, new scalars per step.
  add_test(NAME paraview_time_steps_keep_preparation
    COMMAND bash ${PROJECT_SOURCE_DIR}/vtk/tests/xvfb_retry.sh pvbatch
            ${CMAKE_CURRENT_SOURCE_DIR}/tests/pvbatch_time_steps.py ${TETCAST_PARAVIEW_PLUGIN_FILE}
            ${CMAKE_CURRENT_BINARY_DIR}/test_output/time_steps)
  set_tests_properties(paraview_time_steps_keep_preparation PROPERTIES TIMEOUT 600 RESOURCE_LOCK x_display)
endif()
