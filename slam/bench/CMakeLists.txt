# Google Benchmark microbenchmarks of SLAM (figures: docs/BENCHMARKS.md).

# front end (slam-frontend): FeatureTracker::track per frame on real and rendered frames
add_executable(geoposed_slam_frontend_bench frontend_bench.cpp)
target_link_libraries(geoposed_slam_frontend_bench PRIVATE geoposed::slam geoposed::images
  benchmark::benchmark)
target_compile_definitions(geoposed_slam_frontend_bench PRIVATE
  GEOPOSED_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")

add_executable(geoposed_geometry_bench geometry_bench.cpp)  # slam-geometry
target_link_libraries(geoposed_geometry_bench PRIVATE geoposed::slam benchmark::benchmark)

# slam-ba: local bundle adjustment (the synthetic scene is the tests' ba_scene.hpp).
add_executable(geoposed_ba_bench ba_bench.cpp)
target_include_directories(geoposed_ba_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/slam)
target_link_libraries(geoposed_ba_bench PRIVATE geoposed::slam benchmark::benchmark)

# slam-loop: loop detection + verification on the tests' synthetic loop (loop_scene.hpp).
add_executable(geoposed_loop_bench loop_bench.cpp)
target_include_directories(geoposed_loop_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/slam)
target_link_libraries(geoposed_loop_bench PRIVATE geoposed::slam opencv_imgproc benchmark::benchmark)
