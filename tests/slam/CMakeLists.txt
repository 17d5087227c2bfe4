# SLAM tests: one executable per part (see docs/slam.md).

# front end (slam-frontend): CameraModel, FeatureTracker
geoposed_test(slam_frontend_tests
  SOURCES camera_model_test.cpp feature_tracker_test.cpp session_frames.cpp
  LIBS geoposed::slam geoposed::images geoposed::simulate opencv_imgproc opencv_calib3d)

# slam-geometry
geoposed_test(slam_geometry_tests
  SOURCES geometry_test.cpp
  LIBS geoposed::slam)

# slam-system: VisualSlam on rendered sessions (simulated through the geoposed binary),
# its map and keyframe policy.
geoposed_test(slam_system_tests SOURCES visual_slam_test.cpp keyframe_policy_test.cpp
  LIBS geoposed::slam geoposed::images geoposed::core)

# slam-ba: the residuals (one test file each) and bundle_adjust().
geoposed_test(slam_ba_tests
  SOURCES reprojection_error_test.cpp gnss_anchor_error_test.cpp relative_pose_error_test.cpp
          pose_prior_error_test.cpp gnss_biased_anchor_error_test.cpp
          gnss_bias_gauss_markov_error_test.cpp gnss_bias_prior_error_test.cpp
          bundle_adjuster_test.cpp gnss_bias_ba_test.cpp correlated_prior_test.cpp
  LIBS geoposed::slam Ceres::ceres)

# slam-loop: keyframe descriptors and LoopCloser on a synthetic map with a loop.
geoposed_test(slam_loop_tests SOURCES loop_closer_test.cpp
  LIBS geoposed::slam opencv_imgproc)

# slam-visiononly: the start without priors (no GNSS), on synthetic data and the EuRoC clip.
geoposed_test(slam_vision_only_tests SOURCES vision_only_test.cpp
  LIBS geoposed::slam geoposed::core nlohmann_json::nlohmann_json)

# slam-calib: CheckerboardCalibrator on OpenCV's sample views (opencv-doc) and rendered boards.
geoposed_test(slam_calib_tests SOURCES checkerboard_calibrator_test.cpp
  LIBS geoposed::calib opencv_imgcodecs opencv_imgproc opencv_calib3d fmt::fmt)
