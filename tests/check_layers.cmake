# Checks that the stages' includes point down (docs/design.md, "Design"):
# a file under src/<folder> or simd/ may include headers of its own layer
# and of the layers below it only, and no stage below src/render includes
# the public render header. Run by ctest: cmake -DSOURCE_DIR=... -P this.
set(layers
  "memory simd progress"              # 0: allocation, the kernels, progress counting
  "cells"                             # 1
  "tetrahedralize"                    # 2
  "io mesh demo"                      # 3: files and arrays to tet meshes
  "connectivity integration"          # 4: Prep.I; the integrators
  "scene"                             # 5: the prepared mesh
  "view"                              # 6: Prep.II
  "visibility"                        # 7
  "traversal"                         # 8
  "render image"                      # 9: the public calls
  "verify"                            # 10
  "cli")                              # 11
set(rank 0)
foreach(layer IN LISTS layers)
  separate_arguments(folders UNIX_COMMAND "${layer}")
  foreach(folder IN LISTS folders)
    set(rank_${folder} ${rank})
  endforeach()
  math(EXPR rank "${rank} + 1")
endforeach()

set(failures "")
file(GLOB_RECURSE sources RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/src/*.?pp ${SOURCE_DIR}/simd/*.?pp)
foreach(source IN LISTS sources)
  if(source MATCHES "^simd/")
    set(folder simd)
  else()
    string(REGEX REPLACE "^src/([^/]+)/.*" "\\1" folder "${source}")
  endif()
  if(NOT DEFINED rank_${folder})
    string(APPEND failures "\n  ${source}: folder '${folder}' has no layer in tests/check_layers.cmake")
    continue()
  endif()
  file(STRINGS ${SOURCE_DIR}/${source} includes REGEX "^#include \"[a-z_]+/")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^#include \"([a-z_]+)/([^\"]+)\".*" "\\1;\\2" parts "${line}")
    list(GET parts 0 target)
    list(GET parts 1 header)
    if(target STREQUAL "tetcast")
      if(header STREQUAL "render.hpp" AND rank_${folder} LESS ${rank_render})
        string(APPEND failures "\n  ${source}: includes tetcast/render.hpp, above its layer")
      endif()
    elseif(NOT DEFINED rank_${target})
      string(APPEND failures "\n  ${source}: includes '${target}/${header}' of no known layer")
    elseif(rank_${target} GREATER rank_${folder})
      string(APPEND failures "\n  ${source} (${folder}) includes ${target}/${header}, a higher layer")
    endif()
  endforeach()
endforeach()
if(failures)
  message(FATAL_ERROR "includes that point up:${failures}")
endif()
list(LENGTH sources count)
message(STATUS "layers: ${count} files, every include points down")
