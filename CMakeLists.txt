cmake_minimum_required(VERSION 3.22)
# C for MPI's C bindings, which ParaView's VTK::mpi module needs.
project(tetcast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TETCAST_BUILD_TESTS "Build the tests" ON)
option(TETCAST_BUILD_BENCH "Build the benchmarks" ON)
option(TETCAST_BUILD_FUZZ "Build the libFuzzer targets (clang)" OFF)

find_package(TBB REQUIRED)
# Image output (OpenImageIO) and the Exodus II reader (libexodusii and
# netCDF) can be left out where their libraries are missing (the arm64
# cross build, scripts/check.sh arm64): write_image() and the reader then
# throw an error saying so.
option(TETCAST_WITH_OPENIMAGEIO "Image output (.png, .exr) through OpenImageIO" ON)
option(TETCAST_WITH_EXODUS "The Exodus II reader (libexodusii, netCDF)" ON)
option(TETCAST_WITH_COMPRESSION "Compressed .vtu arrays (zlib through libdeflate, LZ4, LZMA); off: refused with a message" ON)
if(TETCAST_WITH_OPENIMAGEIO)
  find_package(OpenImageIO REQUIRED)
endif()
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)
# Embree is for the references alone (the verify command, the tests, the
# benchmarks): an embedder's build of the core leaves them out.
option(TETCAST_BUILD_VERIFY "The references behind `tetcast verify`, the tests and the benchmarks (Embree)" ON)
if(NOT TETCAST_BUILD_VERIFY AND (TETCAST_BUILD_TESTS OR TETCAST_BUILD_BENCH))
  message(FATAL_ERROR "the tests and benchmarks compare with the references: with -DTETCAST_BUILD_VERIFY=OFF "
                      "set -DTETCAST_BUILD_TESTS=OFF -DTETCAST_BUILD_BENCH=OFF too")
endif()
if(TETCAST_BUILD_VERIFY)
  find_package(embree 3 REQUIRED)
endif()
# The VTK XML reader: XML, its compressors, base64.
find_package(pugixml REQUIRED)
find_library(TETCAST_B64_LIBRARY b64 REQUIRED)
if(TETCAST_WITH_COMPRESSION)
  find_package(ZLIB REQUIRED)
  find_package(LibLZMA REQUIRED)
  find_library(TETCAST_LZ4_LIBRARY lz4 REQUIRED)
  find_library(TETCAST_DEFLATE_LIBRARY deflate REQUIRED)
endif()

# The Python module is built for Debian's interpreter (/usr/bin/python3)
# unless Python3_EXECUTABLE names another one; it is on by default when
# that interpreter's headers and pybind11 are there (and not in a fuzzing
# build, whose sanitizer flags a Python extension cannot be loaded with).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND AND NOT TETCAST_BUILD_FUZZ)
  set(tetcast_python_default ON)
else()
  set(tetcast_python_default OFF)
endif()
option(TETCAST_BUILD_PYTHON "Build the Python module (pybind11)" ${tetcast_python_default})
find_package(nlohmann_json REQUIRED)
# Exodus II and netCDF: cmake/FindExodusII.cmake.
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
if(TETCAST_WITH_EXODUS)
  find_package(ExodusII REQUIRED)
endif()

include(GNUInstallDirs)

# VTK and ParaView (vtk/, paraview/): ParaView's bundled VTK when ParaView
# is installed (paraview-dev), else a plain VTK >= 9.1. Only the components
# the module and the plug-in use are asked for: a bare find_package(ParaView)
# wants Qt. ParaView's VTK::mpi needs MPI's C bindings found first.
if(NOT TETCAST_BUILD_FUZZ)
  find_package(MPI QUIET COMPONENTS C)
  find_package(ParaView 5.10 QUIET COMPONENTS RemotingViews)
  set(tetcast_vtk_components CommonCore CommonDataModel CommonExecutionModel RenderingCore
                             RenderingVolume RenderingOpenGL2)
  find_package(VTK 9.1 QUIET COMPONENTS ${tetcast_vtk_components} OPTIONAL_COMPONENTS WrappingPythonCore)
endif()
set(tetcast_vtk_default OFF)
if(VTK_FOUND AND TARGET VTK::RenderingVolume AND TARGET VTK::RenderingOpenGL2)
  set(tetcast_vtk_default ON)
endif()
option(TETCAST_BUILD_VTK "Build the VTK module vtkTetcastVolumeMapper (vtk/)" ${tetcast_vtk_default})
set(tetcast_vtk_python_default OFF)
if(TETCAST_BUILD_VTK AND TARGET VTK::WrappingPythonCore AND TARGET VTK::WrapPython)
  set(tetcast_vtk_python_default ON)
endif()
option(TETCAST_BUILD_VTK_PYTHON "Wrap the VTK module for VTK's Python" ${tetcast_vtk_python_default})
set(tetcast_paraview_default OFF)
if(TETCAST_BUILD_VTK AND ParaView_FOUND)
  set(tetcast_paraview_default ON)
endif()
option(TETCAST_BUILD_PARAVIEW "Build the ParaView plug-in (paraview/)" ${tetcast_paraview_default})

# One copy of the packet kernels per instruction set of the table
# (include/tetcast/isa_table.def) of the target's architecture, each with
# the table's flags; simd/dispatch.cpp picks one at run time, so the rest
# of the library stays baseline for the architecture.
# Branch targets and loops on 32-byte boundaries: the same AVX-512 walk
# ran 3-6% faster so on Zen 5 (two copies in one process; with GCC's
# default padding its speed moved by up to 4% with where the linker put
# it), and AVX2's no slower (docs/performance.md, "Kernel alignment").
# The inlining budget is raised for the kernels: with a walker instantiated
# for every blend mode, isosurfaces and shading, GCC's default unit-growth
# limits stopped inlining into the composite walker, and its walk on Blunt
# Fin ran 24-28% slower (AVX-512 exact 36.1 against 29.3 ms; restored with
# these, docs/performance.md "Blend modes and isosurfaces").
set(TETCAST_KERNEL_OPTIONS "")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(TETCAST_KERNEL_OPTIONS "-falign-loops=32;-falign-jumps=32;--param=inline-unit-growth=400;--param=large-function-growth=800")
endif()
include(TetcastIsaTable)
tetcast_isa_kernels(TETCAST_KERNEL_SOURCES)

add_library(tetcast
  src/mesh/mesh.cpp
  src/mesh/from_cells.cpp
  src/cells/cell_mesh.cpp
  src/tetrahedralize/tetrahedralize.cpp
  src/tetrahedralize/structured_grid.cpp
  src/io/load_mesh.cpp
  src/io/reader_registry.cpp
  src/io/text_cursor.cpp
  src/io/binary_decoder.cpp
  src/io/vtk_reader.cpp
  src/io/vtk_writer.cpp
  src/io/output_file.cpp
  src/io/plot3d_reader.cpp
  src/io/gmsh_reader.cpp
  src/io/tetgen_reader.cpp
  src/io/vtk_xml_reader.cpp
  src/io/vtk_xml_arrays.cpp
  src/io/exodus_reader.cpp
  src/io/pvd_reader.cpp
  src/io/time_series.cpp
  src/demo/demo_mesh.cpp
  src/connectivity/connectivity.cpp
  src/connectivity/curve_order.cpp
  src/view/view_transform.cpp
  src/view/near_zone.cpp
  src/visibility/visibility.cpp
  src/traversal/walk.cpp
  src/traversal/world_walk.cpp
  src/traversal/packet_walk.cpp
  src/integration/transfer_function.cpp
  src/integration/colormap.cpp
  src/integration/integrator.cpp
  src/integration/shading.cpp
  src/render/prepare.cpp
  src/render/frame.cpp
  src/render/cast.cpp
  src/render/near_zone_cast.cpp
  src/render/isa_choice.cpp
  src/render/first_image.cpp
  src/render/report_json.cpp
  src/render/with_scalars.cpp
  src/image/image_output.cpp
  src/image/lost_pixels.cpp
  src/memory/memory_limit.cpp
  simd/dispatch.cpp
  ${TETCAST_KERNEL_SOURCES}
)
add_library(tetcast::tetcast ALIAS tetcast)
target_include_directories(tetcast
  PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE
    ${PROJECT_SOURCE_DIR}/src
    ${PROJECT_SOURCE_DIR})
target_link_libraries(tetcast
  PUBLIC glm::glm
  PRIVATE TBB::tbb pugixml::pugixml ${TETCAST_B64_LIBRARY} nlohmann_json::nlohmann_json)
if(TETCAST_WITH_COMPRESSION)
  target_link_libraries(tetcast PRIVATE ZLIB::ZLIB LibLZMA::LibLZMA ${TETCAST_LZ4_LIBRARY} ${TETCAST_DEFLATE_LIBRARY})
  set_source_files_properties(src/io/vtk_xml_arrays.cpp PROPERTIES COMPILE_DEFINITIONS TETCAST_HAVE_COMPRESSION=1)
endif()
# (The definitions on the one file each that needs them.)
if(TETCAST_WITH_OPENIMAGEIO)
  target_link_libraries(tetcast PRIVATE OpenImageIO::OpenImageIO)
  set_source_files_properties(src/image/image_output.cpp PROPERTIES COMPILE_DEFINITIONS TETCAST_HAVE_OPENIMAGEIO=1)
endif()
if(TETCAST_WITH_EXODUS)
  target_link_libraries(tetcast PRIVATE ExodusII::ExodusII)
  set_source_files_properties(src/io/exodus_reader.cpp PROPERTIES COMPILE_DEFINITIONS TETCAST_HAVE_EXODUS=1)
endif()
# The edge functions must round the same way wherever they are inlined:
# a contracted (fused) multiply-add in one place and not in another would
# break the consistency of shared edges that keeps rays from being lost.
target_compile_options(tetcast PRIVATE -ffp-contract=off -Wall -Wextra)

# The references behind `tetcast verify` (and the tests): the brute-force
# renderer in double precision and Embree's hits on the boundary triangles.
if(TETCAST_BUILD_VERIFY)
  add_library(tetcast_verify STATIC src/verify/brute_force.cpp src/verify/embree_scene.cpp src/verify/verify.cpp)
  target_include_directories(tetcast_verify PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(tetcast_verify PUBLIC tetcast embree TBB::tbb)
  target_compile_options(tetcast_verify PRIVATE -ffp-contract=off -Wall -Wextra)
endif()

add_executable(tetcast_cli src/cli/main.cpp src/cli/animate.cpp src/cli/progress_line.cpp)
set_target_properties(tetcast_cli PROPERTIES OUTPUT_NAME tetcast)
target_link_libraries(tetcast_cli PRIVATE tetcast CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
if(TETCAST_BUILD_VERIFY)
  target_link_libraries(tetcast_cli PRIVATE tetcast_verify)
  target_compile_definitions(tetcast_cli PRIVATE TETCAST_HAVE_VERIFY=1)
endif()
target_include_directories(tetcast_cli PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})

install(TARGETS tetcast EXPORT tetcastTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS tetcast_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tetcast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT tetcastTargets NAMESPACE tetcast::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/tetcastConfig.cmake.in
  ${PROJECT_BINARY_DIR}/tetcastConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tetcastConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tetcastConfig.cmake
              ${PROJECT_BINARY_DIR}/tetcastConfigVersion.cmake
              cmake/FindExodusII.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetcast)

if(TETCAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TETCAST_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TETCAST_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "TETCAST_BUILD_PYTHON needs pybind11 (pybind11-dev) and Python 3 headers (python3-dev)")
  endif()
  add_subdirectory(python)
endif()
if(TETCAST_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(TETCAST_BUILD_VTK)
  add_subdirectory(vtk)
endif()
if(TETCAST_BUILD_PARAVIEW)
  if(NOT TETCAST_BUILD_VTK)
    message(FATAL_ERROR "TETCAST_BUILD_PARAVIEW needs TETCAST_BUILD_VTK")
  endif()
  add_subdirectory(paraview)
endif()
