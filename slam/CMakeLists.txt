# geoposed::slam: keyframe monocular SLAM anchored to GNSS (issue 12). See docs/slam.md.
# Each part lists its own sources (one per line) and private dependencies.
add_library(geoposed_slam STATIC
  # front end (slam-frontend)
  src/camera_model.cpp
  src/feature_tracker.cpp
  src/geometry.cpp  # slam-geometry: OpenGV RANSAC wrappers, triangulation
  # slam-ba: residuals and bundle adjustment (Ceres)
  src/residuals/reprojection_error.cpp
  src/residuals/gnss_anchor_error.cpp
  src/residuals/gnss_biased_anchor_error.cpp
  src/residuals/gnss_bias_gauss_markov_error.cpp
  src/residuals/gnss_bias_prior_error.cpp
  src/residuals/relative_pose_error.cpp
  src/residuals/pose_prior_error.cpp
  src/bundle_adjuster.cpp
  # slam-system: VisualSlam, its map and keyframe policy
  src/visual_slam.cpp
  src/correlated_prior.cpp  # slam-orient: pose priors de-weighted for their time correlation
  src/slam_map.cpp
  src/keyframe_policy.cpp
  # slam-loop: loop closure (descriptors, detection, verification, merging)
  src/keyframe_descriptors.cpp
  src/grey_image.cpp  # the front end's one image conversion (tracker, descriptors)
  src/loop_closer.cpp

  # slam-visiononly: the start without priors (no GNSS)
  src/vision_only_init.cpp
  src/imu_attitude.cpp

  # slam-refine: the offline bundle-adjusted reference (geoposed refine)
  src/refiner.cpp
)
add_library(geoposed::slam ALIAS geoposed_slam)
target_include_directories(geoposed_slam PUBLIC include)
target_link_libraries(geoposed_slam
  PUBLIC geoposed::core geoposed::options opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc opencv_video opencv_calib3d  # front end
  PRIVATE opencv_features2d  # slam-loop: ORB descriptors, Hamming matching
  PRIVATE opengv  # slam-geometry
  PRIVATE Ceres::ceres  # slam-ba
)

if(GEOPOSED_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# geoposed::calib: camera intrinsics from checkerboard views (`geoposed calibrate camera`;
# docs/slam.md, "Camera calibration"). Apart from geoposed::slam: the command needs no SLAM.
add_library(geoposed_calib STATIC src/checkerboard_calibrator.cpp)
add_library(geoposed::calib ALIAS geoposed_calib)
target_include_directories(geoposed_calib PUBLIC include)
target_link_libraries(geoposed_calib
  PUBLIC geoposed::core geoposed::options opencv_core
  PRIVATE opencv_imgproc opencv_calib3d Eigen3::Eigen fmt::fmt)
