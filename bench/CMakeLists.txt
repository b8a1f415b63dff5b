find_package(benchmark REQUIRED)
find_package(embree 3 REQUIRED)
