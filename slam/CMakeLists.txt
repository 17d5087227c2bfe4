# geoposed::slam: the visual SLAM back end (see docs/slam.md).
add_library(geoposed_slam
  # slam-ba: residuals and bundle adjustment (Ceres)
  src/residuals/reprojection_error.cpp
  src/residuals/gnss_anchor_error.cpp
  src/residuals/relative_pose_error.cpp
  src/residuals/pose_prior_error.cpp
  src/bundle_adjuster.cpp
)
add_library(geoposed::slam ALIAS geoposed_slam)
target_include_directories(geoposed_slam PUBLIC include)
target_link_libraries(geoposed_slam PUBLIC geoposed::core opencv_core Eigen3::Eigen
  PRIVATE Ceres::ceres)  # slam-ba

if(GEOPOSED_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
