# Installs the build tree into a private prefix, then builds and runs
# docs/example against that prefix alone, the way a user of the package
# would. Run by ctest:
#   cmake -DSOURCE_DIR=<source> -DBINARY_DIR=<build> -P install_example.cmake
foreach(var SOURCE_DIR BINARY_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_example.cmake: -D${var}=... is required")
  endif()
endforeach()

set(work ${BINARY_DIR}/installed_package_example)
set(prefix ${work}/prefix)
set(example_build ${work}/build)
set(run_dir ${work}/run)
# Start from nothing, so files left by an earlier run cannot hide a missing install rule.
file(REMOVE_RECURSE ${work})
file(MAKE_DIRECTORY ${run_dir})

function(run step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status COMMAND_ECHO STDOUT)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "installed_package_example: ${step} failed (${status})")
  endif()
endfunction()

run(install ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${prefix})
run(configure ${CMAKE_COMMAND} -S ${SOURCE_DIR}/docs/example -B ${example_build}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run(build ${CMAKE_COMMAND} --build ${example_build})

execute_process(COMMAND ${example_build}/example WORKING_DIRECTORY ${run_dir}
                RESULT_VARIABLE status COMMAND_ECHO STDOUT)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "installed_package_example: the example failed (${status})")
endif()
if(NOT EXISTS ${run_dir}/example.png)
  message(FATAL_ERROR "installed_package_example: the example wrote no example.png")
endif()
