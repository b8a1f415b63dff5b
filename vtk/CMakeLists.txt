# The VTK module (vtkTetcastVolumeMapper) and its Python wrapping, built
# against the VTK found at the top level: ParaView's bundled VTK or a plain
# VTK >= 9.1. The module's library and its Python package go to
# ${PROJECT_BINARY_DIR}/vtk/{lib,python}.
# VTK modules and their Python wrapping are shared libraries (the tetcast
# library itself stays static and is linked into them).
set(BUILD_SHARED_LIBS ON)
vtk_module_scan(
  MODULE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/module/vtk.module
  REQUEST_MODULES Tetcast::VolumeMapper
  PROVIDES_MODULES tetcast_vtk_modules
  HIDE_MODULES_FROM_CACHE ON)
vtk_module_build(
  MODULES ${tetcast_vtk_modules}
  INSTALL_EXPORT TetcastVTK
  PACKAGE TetcastVTK
  HEADERS_DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tetcast/vtk
  CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast-vtk
  LIBRARY_DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE_DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME_DESTINATION ${CMAKE_INSTALL_BINDIR})

if(TETCAST_BUILD_VTK_PYTHON)
  # `from tetcast_vtk import vtkTetcastVolumeMapper` (the package's
  # __init__ imports the wrapped module and VTK's volume rendering).
  vtk_module_wrap_python(
    MODULES ${tetcast_vtk_modules}
    TARGET TetcastVTK::Python
    PYTHON_PACKAGE tetcast_vtk
    MODULE_DESTINATION python
    LIBRARY_DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INSTALL_EXPORT TetcastVTKPython
    CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast-vtk
    BUILD_STATIC OFF
    INSTALL_HEADERS OFF)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/python/__init__.py
                 ${PROJECT_BINARY_DIR}/python/tetcast_vtk/__init__.py COPYONLY)
endif()

if(TETCAST_BUILD_TESTS AND TETCAST_BUILD_VTK_PYTHON)
  # Against VTK's Bunyk ray caster in the same kind of window (off screen,
  # under xvfb-run).
  find_program(TETCAST_XVFB_RUN xvfb-run)
  if(TETCAST_XVFB_RUN)
    add_test(NAME vtk_mapper_vs_bunyk
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/compare_with_bunyk.py)
    set_tests_properties(vtk_mapper_vs_bunyk PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 600 RESOURCE_LOCK x_display)
    # Random data ranges with a diverging map all render; a refusal is
    # written in the view.
    add_test(NAME vtk_mapper_transfer_ranges
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/transfer_range_sweep.py)
    set_tests_properties(vtk_mapper_transfer_ranges PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    # Vector arrays by the colour function's VectorMode / VectorComponent.
    add_test(NAME vtk_mapper_vector_modes
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/vector_modes.py)
    set_tests_properties(vtk_mapper_vector_modes PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    # SetBlendMode's modes against analytic values.
    add_test(NAME vtk_mapper_blend_modes
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/blend_modes.py)
    set_tests_properties(vtk_mapper_blend_modes PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    # ISOSURFACE_BLEND against vtkContourFilter in the same window.
    add_test(NAME vtk_mapper_isosurface_vs_contour
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/isosurface_vs_contour.py)
    set_tests_properties(vtk_mapper_isosurface_vs_contour PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    # Interactive frames at reduced resolution, still ones at full.
    # ShadeOn against VTK's GPU ray caster with ShadeOn on a resampled copy.
    add_test(NAME vtk_mapper_shading_vs_gpu
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/shading_vs_gpu.py)
    set_tests_properties(vtk_mapper_shading_vs_gpu PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display SKIP_RETURN_CODE 77)
    add_test(NAME vtk_mapper_interactive_frames
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/interactive_frames.py)
    set_tests_properties(vtk_mapper_interactive_frames PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    add_test(NAME vtk_mapper_time_steps
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/time_steps_keep_preparation.py)
    set_tests_properties(vtk_mapper_time_steps PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    # Progress events (ProgressEvent) during a Render.
    add_test(NAME vtk_mapper_progress_events
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/progress_events.py)
    set_tests_properties(vtk_mapper_progress_events PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
    add_test(NAME vtk_docs_example
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_docs_example.py)
    set_tests_properties(vtk_docs_example PROPERTIES
      ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python TIMEOUT 300 RESOURCE_LOCK x_display)
  endif()
endif()
