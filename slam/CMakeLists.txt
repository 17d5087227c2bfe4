# geoposed::slam: keyframe monocular SLAM anchored to GNSS (issue 12). See docs/slam.md.
# Each part lists its own sources (one per line) and private dependencies.
add_library(geoposed_slam
  src/geometry.cpp  # slam-geometry: OpenGV RANSAC wrappers, triangulation
)
add_library(geoposed::slam ALIAS geoposed_slam)
target_include_directories(geoposed_slam PUBLIC include)
target_link_libraries(geoposed_slam
  PUBLIC geoposed::core geoposed::options opencv_core Eigen3::Eigen
  PRIVATE opengv  # slam-geometry
)

if(GEOPOSED_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
