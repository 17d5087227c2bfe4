# geoposed::slam: keyframe monocular SLAM anchored to GNSS (docs/slam.md, issue 12).
add_library(geoposed_slam STATIC
  # slam-system: VisualSlam, its map and keyframe policy
  src/visual_slam.cpp
  src/slam_map.cpp
  src/keyframe_policy.cpp
)
add_library(geoposed::slam ALIAS geoposed_slam)
target_include_directories(geoposed_slam PUBLIC include)
target_link_libraries(geoposed_slam
  PUBLIC geoposed::core opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc opencv_video opencv_calib3d opengv Ceres::ceres)
