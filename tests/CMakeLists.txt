find_package(GTest REQUIRED)
include(GoogleTest)

# The independent references (brute-force renderer, Embree scene) are
# tetcast_verify's (src/verify/, built at the top level); this target adds
# what every test needs besides.
add_library(tetcast_test_reference INTERFACE)
target_include_directories(tetcast_test_reference INTERFACE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}
                                                            ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetcast_test_reference INTERFACE tetcast_verify tetcast GTest::gtest embree TBB::tbb)
# Same rounding as the library where the tests inline its edge tests.
target_compile_options(tetcast_test_reference INTERFACE -ffp-contract=off)
target_compile_definitions(tetcast_test_reference INTERFACE TETCAST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           TETCAST_CLI_PATH="$<TARGET_FILE:tetcast_cli>")

# One executable per tests/<folder>/test_*.cpp; each sees the library's
# internals (src/, simd/) because the tests check the stages one by one.
# The folders are the stages they test (io, tetrahedralize, connectivity,
# integration, simd, view, traversal, render, verify); system/ holds the
# tests of the whole (soak, stress, hostile and bad input, the samples).
file(GLOB TETCAST_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
# Built without image output or the Exodus reader (the arm64 cross build):
# the tests that read images back or read Exodus files are left out.
if(NOT TETCAST_WITH_OPENIMAGEIO)
  list(FILTER TETCAST_TEST_SOURCES EXCLUDE REGEX "/test_(samples|first_image)\\.cpp$")
endif()
if(NOT TETCAST_WITH_EXODUS)
  list(FILTER TETCAST_TEST_SOURCES EXCLUDE REGEX "/test_(exodus_reader|convert)\\.cpp$")
endif()
foreach(source ${TETCAST_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tetcast_test_reference GTest::gtest_main)
  if(TETCAST_WITH_OPENIMAGEIO)
    target_link_libraries(${name} PRIVATE OpenImageIO::OpenImageIO)
    target_compile_definitions(${name} PRIVATE TETCAST_HAVE_OPENIMAGEIO=1)
  endif()
  add_dependencies(${name} tetcast_cli)
  # Tests that open windows under xvfb-run take turns: Xvfb servers
  # started side by side now and then lose their connections.
  set(lock)
  if(name STREQUAL "test_vtk_bunyk")
    set(lock RESOURCE_LOCK x_display)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ${lock})
endforeach()

# The example in docs/ builds against an installed tetcast package.
add_test(NAME installed_package_example
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example.cmake)
set_tests_properties(installed_package_example PROPERTIES TIMEOUT 900)

# The stages' includes point down (docs/design.md).
add_test(NAME layers_point_down
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
