add_library(geoposed_fusion_test_support STATIC synthetic.cpp)
target_include_directories(geoposed_fusion_test_support PUBLIC .)
target_link_libraries(geoposed_fusion_test_support PUBLIC geoposed::fusion)

geoposed_test(fusion_tests
  SOURCES so3_test.cpp chi_square_test.cpp ekf_update_test.cpp imu_propagator_test.cpp
          gnss_position_update_test.cpp gnss_velocity_update_test.cpp
          gnss_measurement_test.cpp mag_heading_update_test.cpp
          zero_velocity_update_test.cpp pose_update_test.cpp stationary_detector_test.cpp
          initializer_test.cpp yaw_gsf_test.cpp estimator_test.cpp consistency_test.cpp
          mag_calibration_test.cpp yaw_reset_test.cpp vertical_channel_test.cpp
          gnss_only_estimate_test.cpp declination_test.cpp estimator_config_test.cpp
  LIBS geoposed::fusion geoposed_fusion_test_support)
