# Google Benchmark microbenchmarks of the SLAM back end (figures: docs/BENCHMARKS.md).
# slam-ba: local bundle adjustment (the synthetic scene is the tests' ba_scene.hpp).
add_executable(geoposed_ba_bench ba_bench.cpp)
target_include_directories(geoposed_ba_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/slam)
target_link_libraries(geoposed_ba_bench PRIVATE geoposed::slam benchmark::benchmark)
