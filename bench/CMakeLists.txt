find_package(benchmark REQUIRED)
find_package(embree 3 REQUIRED)

# Three kinds of benchmark, a folder each:
#   micro/  one kernel or stage alone (point-in-triangle, integrators, the
#           walks, Embree's hits, the split, the readers);
#   frame/  whole frames and file-to-image runs (bench_frame.cpp,
#           tetcast_prep_stages, the Python, VTK and time-series scripts);
#   ab/     experiments that compare two ways (the curve order, Google
#           Highway's vectors, VTK's implementation of the paper).
# One executable of the Google Benchmark benchmarks of micro/ and frame/
# (bench_*.cpp); never run by ctest (it takes minutes and its numbers are
# not pass/fail). It sees the library's internals to time the stages one
# by one.
file(GLOB TETCAST_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/bench_*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/frame/bench_*.cpp)
add_executable(tetcast_bench bench_main.cpp bench_common.cpp ${TETCAST_BENCH_SOURCES})
target_include_directories(tetcast_bench PRIVATE
  ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/ab)
find_package(ZLIB REQUIRED)  # (bench_readers writes zlib-compressed files)
target_link_libraries(tetcast_bench PRIVATE tetcast benchmark::benchmark embree TBB::tbb ZLIB::ZLIB)
# Same rounding as the library: the inlined edge tests must not be fused.
target_compile_options(tetcast_bench PRIVATE -ffp-contract=off -Wall -Wextra)
target_compile_definitions(tetcast_bench PRIVATE TETCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Google Highway, only to compare its vectors with tetcast's own wrappers
# on the point-in-triangle kernel (BM_highway_point_in_triangle), when
# installed (Debian: libhwy-dev); the project does not otherwise use it.
find_package(hwy QUIET)
if(hwy_FOUND)
  target_sources(tetcast_bench PRIVATE ab/highway_edge_test.cpp)
  target_link_libraries(tetcast_bench PRIVATE hwy::hwy)
  target_compile_definitions(tetcast_bench PRIVATE TETCAST_HAVE_HIGHWAY=1)
  message(STATUS "Highway found: benchmarking it beside tetcast's vector wrappers")
endif()

# The side-by-side with VTK's implementation of the same algorithm, only
# when VTK is installed (Debian: libvtk9-dev; run under xvfb-run, see
# scripts/vtk_compare.sh). Not needed for anything else.
find_package(VTK 9 QUIET COMPONENTS CommonCore IOLegacy RenderingCore RenderingVolume
             RenderingOpenGL2 RenderingVolumeOpenGL2)
if(VTK_FOUND)
  add_executable(tetcast_vtk_compare ab/vtk_compare.cpp)
  target_include_directories(tetcast_vtk_compare PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(tetcast_vtk_compare PRIVATE tetcast CLI11::CLI11 ${VTK_LIBRARIES})
  vtk_module_autoinit(TARGETS tetcast_vtk_compare MODULES ${VTK_LIBRARIES})
  message(STATUS "VTK ${VTK_VERSION} found: building tetcast_vtk_compare")
  # ParaView's bundled VTK (what the set-up installs) is a Debug build,
  # about 3x slower than Debian's libvtk9-dev: the tool says so when it
  # runs, so that its ratios are not taken for the Release ones.
  if(VTK_DIR MATCHES "paraview")
    target_compile_definitions(tetcast_vtk_compare PRIVATE TETCAST_VTK_FROM_PARAVIEW=1)
  endif()
endif()

# Plain executables for Prep.I and memory (docs/performance.md, "Prep.I,
# peak memory and a 50 M-tet mesh").
foreach(tool frame/prep_stages ab/curve_order_ab)
  get_filename_component(name ${tool} NAME)
  add_executable(tetcast_${name} ${tool}.cpp)
  target_include_directories(tetcast_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(tetcast_${name} PRIVATE tetcast TBB::tbb)
endforeach()
