# geoposed::fusion: the error-state EKF (IMU + GNSS + magnetometer + ZUPT + delayed poses).
# See docs/fusion.md.
add_library(geoposed_fusion
  src/so3.cpp
  src/state.cpp
  src/chi_square.cpp
  src/imu_propagator.cpp
  src/gnss_position_update.cpp
  src/gnss_velocity_update.cpp
  src/gnss_measurement.cpp
  src/gnss_only_estimate.cpp
  src/mag_heading_update.cpp
  src/mag_field_reference.cpp
  src/mag_calibration.cpp
  src/zero_velocity_update.cpp
  src/pose_update.cpp
  src/stationary_detector.cpp
  src/yaw_gsf.cpp
  src/initializer.cpp
  src/estimator_config.cpp
  src/estimator.cpp
)
add_library(geoposed::fusion ALIAS geoposed_fusion)
target_include_directories(geoposed_fusion PUBLIC include)
target_link_libraries(geoposed_fusion PUBLIC geoposed::core geoposed::options Eigen3::Eigen
  PRIVATE Boost::headers)  # header-only Boost.Math: chi-square

if(GEOPOSED_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
