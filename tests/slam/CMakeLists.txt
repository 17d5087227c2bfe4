# slam-ba: the residuals (one test file each) and bundle_adjust().
geoposed_test(slam_ba_tests
  SOURCES reprojection_error_test.cpp gnss_anchor_error_test.cpp relative_pose_error_test.cpp
          pose_prior_error_test.cpp bundle_adjuster_test.cpp
  LIBS geoposed::slam Ceres::ceres)
