# A program that uses an installed tetcast, as any other project would:
#   cmake -S docs/example -B example-build -DCMAKE_PREFIX_PATH=/where/tetcast/is
#   cmake --build example-build && example-build/example
cmake_minimum_required(VERSION 3.22)
project(tetcast_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(tetcast REQUIRED)

add_executable(example main.cpp)
target_link_libraries(example tetcast::tetcast)
