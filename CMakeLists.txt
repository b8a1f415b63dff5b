cmake_minimum_required(VERSION 3.22)
project(tetcast VERSION 0.1.0 LANGUAGES CXX)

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
find_package(OpenImageIO REQUIRED)
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)
# Exodus II and netCDF: cmake/FindExodusII.cmake.
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(ExodusII REQUIRED)

include(GNUInstallDirs)

add_library(tetcast
  src/mesh/mesh.cpp
  src/mesh/from_cells.cpp
  src/cells/cell_mesh.cpp
  src/tetrahedralize/tetrahedralize.cpp
  src/io/load_mesh.cpp
  src/io/reader_registry.cpp
  src/io/vtk_reader.cpp
  src/io/vtk_writer.cpp
  src/io/plot3d_reader.cpp
  src/io/exodus_reader.cpp
  src/io/structured_grid.cpp
  src/demo/demo_mesh.cpp
  src/connectivity/connectivity.cpp
  src/view/view_transform.cpp
  src/visibility/visibility.cpp
  src/traversal/walk.cpp
  src/traversal/packet_walk.cpp
  src/integration/transfer_function.cpp
  src/integration/integrator.cpp
  src/render/render.cpp
  src/image/image_output.cpp
  simd/dispatch.cpp
  simd/kernels_sse4.cpp
  simd/kernels_avx2.cpp
  simd/kernels_avx512.cpp
)
# One copy of the packet kernels per instruction set; simd/dispatch.cpp
# picks one at run time, so the rest of the library stays baseline x86-64.
set_source_files_properties(simd/kernels_sse4.cpp PROPERTIES COMPILE_OPTIONS "-msse4.2")
set_source_files_properties(simd/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
set_source_files_properties(simd/kernels_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512bw;-mavx512vl;-mavx2;-mfma")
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
  PRIVATE TBB::tbb OpenImageIO::OpenImageIO ExodusII::ExodusII)
# The edge functions must round the same way wherever they are inlined:
# a contracted (fused) multiply-add in one place and not in another would
# break the consistency of shared edges that keeps rays from being lost.
target_compile_options(tetcast PRIVATE -ffp-contract=off -Wall -Wextra)

add_executable(tetcast_cli src/cli/main.cpp)
set_target_properties(tetcast_cli PROPERTIES OUTPUT_NAME tetcast)
target_link_libraries(tetcast_cli PRIVATE tetcast CLI11::CLI11 TBB::tbb)
target_include_directories(tetcast_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)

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
if(TETCAST_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
