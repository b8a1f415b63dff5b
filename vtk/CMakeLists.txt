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
  # The mapper's tests: Python scripts in tests/ against VTK's own
  # renderers and filters, in off-screen windows under xvfb-run (through
  # xvfb_retry.sh), one X display at a time. A script exits 77 to skip.
  find_program(TETCAST_XVFB_RUN xvfb-run)
  function(tetcast_vtk_test name script timeout)
    add_test(NAME ${name}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/xvfb_retry.sh ${Python3_EXECUTABLE}
              ${CMAKE_CURRENT_SOURCE_DIR}/tests/${script})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT PYTHONPATH=${PROJECT_BINARY_DIR}/python
                         TIMEOUT ${timeout} RESOURCE_LOCK x_display SKIP_RETURN_CODE 77)
  endfunction()
  if(TETCAST_XVFB_RUN)
    # Against VTK's Bunyk ray caster in the same kind of window.
    tetcast_vtk_test(vtk_mapper_vs_bunyk compare_with_bunyk.py 600)
    # Random data ranges with a diverging map all render; a refusal is
    # written in the view.
    tetcast_vtk_test(vtk_mapper_transfer_ranges transfer_range_sweep.py 300)
    # Vector arrays by the colour function's VectorMode / VectorComponent.
    tetcast_vtk_test(vtk_mapper_vector_modes vector_modes.py 300)
    # SetBlendMode's modes against analytic values.
    tetcast_vtk_test(vtk_mapper_blend_modes blend_modes.py 300)
    # ISOSURFACE_BLEND against vtkContourFilter in the same window.
    tetcast_vtk_test(vtk_mapper_isosurface_vs_contour isosurface_vs_contour.py 300)
    # ShadeOn against VTK's GPU ray caster with ShadeOn on a resampled copy.
    tetcast_vtk_test(vtk_mapper_shading_vs_gpu shading_vs_gpu.py 300)
    # Interactive frames at reduced resolution, still ones at full.
    tetcast_vtk_test(vtk_mapper_interactive_frames interactive_frames.py 300)
    # A time series' steps on one preparation.
    tetcast_vtk_test(vtk_mapper_time_steps time_steps_keep_preparation.py 300)
    # Progress events (ProgressEvent) during a Render.
    tetcast_vtk_test(vtk_mapper_progress_events progress_events.py 300)
    # The example of vtk-paraview.md, as written there.
    tetcast_vtk_test(vtk_docs_example run_docs_example.py 300)
  endif()
endif()
