# geoposed::slam: the visual SLAM back end (issue 12). See docs/slam.md.
add_library(geoposed_slam STATIC
  # front end (slam-frontend)
  src/camera_model.cpp
  src/feature_tracker.cpp
  # slam-system: VisualSlam, its map and keyframe policy
  src/visual_slam.cpp
  src/slam_map.cpp
  src/keyframe_policy.cpp
)
add_library(geoposed::slam ALIAS geoposed_slam)
target_include_directories(geoposed_slam PUBLIC include)
target_link_libraries(geoposed_slam
  PUBLIC geoposed::core opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc opencv_video opencv_calib3d)  # front end

if(GEOPOSED_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
