# The Python module `tetcast`: the package in tetcast/ (pure Python) around
# the compiled core _tetcast (tetcast_module.cpp, linked against the static
# library). The build tree's ${PROJECT_BINARY_DIR}/python is importable as
# is (PYTHONPATH=build/python); `cmake --install` puts the package into the
# interpreter's site-packages under CMAKE_INSTALL_PREFIX.
set(TETCAST_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
set(TETCAST_PYTHON_PACKAGE_DIR ${TETCAST_PYTHON_DIR}/tetcast)

pybind11_add_module(tetcast_python MODULE tetcast_module.cpp)
set_target_properties(tetcast_python PROPERTIES
  OUTPUT_NAME _tetcast
  LIBRARY_OUTPUT_DIRECTORY ${TETCAST_PYTHON_PACKAGE_DIR})
target_include_directories(tetcast_python PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_compile_definitions(tetcast_python PRIVATE TETCAST_VERSION="${PROJECT_VERSION}")
target_link_libraries(tetcast_python PRIVATE tetcast TBB::tbb)

# The pure-Python files, copied next to the compiled core on every build.
file(GLOB TETCAST_PYTHON_FILES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/tetcast/*.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tetcast/*.pyi
  ${CMAKE_CURRENT_SOURCE_DIR}/tetcast/py.typed)
set(copied)
foreach(file ${TETCAST_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${TETCAST_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${TETCAST_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${file} VERBATIM)
  list(APPEND copied ${TETCAST_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(tetcast_python_files ALL DEPENDS ${copied})
add_dependencies(tetcast_python tetcast_python_files)

# Where the package goes: the interpreter's own site directory when it lies
# under the prefix (Debian: /usr/local/lib/python3.X/dist-packages for the
# default prefix, /usr/lib/python3/dist-packages for /usr), else the
# standard lib/pythonX.Y/site-packages below the prefix. Always relative,
# so `cmake --install --prefix` is respected.
if(NOT DEFINED TETCAST_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c [=[
import os, sys, sysconfig
prefix = os.path.normpath(sys.argv[1])
# Debian's own scheme first: the default one of its Python points into
# /usr/local, which also lies under the prefix /usr.
candidates = []
if "deb_system" in sysconfig.get_scheme_names():
    candidates.append(sysconfig.get_path("platlib", "deb_system"))
candidates.append(sysconfig.get_path("platlib"))
for path in candidates:
    path = os.path.normpath(path)
    if path.startswith(prefix + os.sep):
        print(os.path.relpath(path, prefix), end="")
        break
else:
    print(os.path.relpath(sysconfig.get_path("platlib", "posix_prefix",
          vars={"base": prefix, "platbase": prefix}), prefix), end="")
]=] ${CMAKE_INSTALL_PREFIX}
    OUTPUT_VARIABLE python_site RESULT_VARIABLE status)
  if(NOT status EQUAL 0 OR python_site STREQUAL "")
    set(python_site ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
  endif()
  set(TETCAST_PYTHON_INSTALL_DIR ${python_site} CACHE STRING
      "Where `cmake --install` puts the Python package, relative to the prefix")
endif()
message(STATUS "tetcast: Python module for ${Python3_EXECUTABLE}, installed into <prefix>/${TETCAST_PYTHON_INSTALL_DIR}")
install(TARGETS tetcast_python LIBRARY DESTINATION ${TETCAST_PYTHON_INSTALL_DIR}/tetcast)
install(FILES ${TETCAST_PYTHON_FILES} DESTINATION ${TETCAST_PYTHON_INSTALL_DIR}/tetcast)

if(TETCAST_BUILD_TESTS)
  # pytest's exit code 5 (no tests collected) must fail too: a test file
  # that stops being found would otherwise pass silently.
  add_test(NAME python_module
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${TETCAST_PYTHON_DIR}
            TETCAST_CLI=$<TARGET_FILE:tetcast_cli> TETCAST_BUILD_DIR=${PROJECT_BINARY_DIR} MPLBACKEND=Agg
            ${Python3_EXECUTABLE} -m pytest ${CMAKE_CURRENT_SOURCE_DIR}/tests -q -p no:cacheprovider
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_module PROPERTIES TIMEOUT 900)
endif()
