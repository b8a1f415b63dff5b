# libFuzzer targets, one per reader: fuzz/fuzz_<reader>.cpp. Built when
# configured with -DTETCAST_BUILD_FUZZ=ON and clang (scripts/check.sh fuzz
# does both); each links the library built with ASan and UBSan.
file(GLOB TETCAST_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${TETCAST_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tetcast)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
