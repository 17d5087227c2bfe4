# SLAM tests: one executable per part (see docs/slam.md).

# front end (slam-frontend): CameraModel, FeatureTracker
geoposed_test(slam_frontend_tests
  SOURCES camera_model_test.cpp feature_tracker_test.cpp session_frames.cpp
  LIBS geoposed::slam geoposed::images geoposed::simulate opencv_imgproc opencv_calib3d)
