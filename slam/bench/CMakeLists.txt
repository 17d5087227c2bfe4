# Google Benchmark microbenchmarks of SLAM's hot paths (figures: docs/BENCHMARKS.md).
add_executable(geoposed_geometry_bench geometry_bench.cpp)  # slam-geometry
target_link_libraries(geoposed_geometry_bench PRIVATE geoposed::slam benchmark::benchmark)
