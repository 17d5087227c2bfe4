geoposed_test(nmea_tests
  SOURCES nmea_parser_test.cpp epoch_assembler_test.cpp gnss_covariance_test.cpp
          clock_model_test.cpp line_assembler_test.cpp tpv_json_test.cpp
  LIBS geoposed::nmea)

geoposed_test(nmea_robustness_tests
  SOURCES nmea_robustness_test.cpp
  LIBS geoposed::nmea)

geoposed_test(gnss_driver_tests
  SOURCES gnss_driver_pty_test.cpp gpiod_pps_test.cpp
  LIBS geoposed::drivers util)

geoposed_test(gnss_cli_tests
  SOURCES gnss_decode_cli_test.cpp gnss_session_pty_test.cpp gpsd_logs_test.cpp
  LIBS geoposed::drivers nlohmann_json::nlohmann_json util)
target_compile_definitions(gnss_cli_tests PRIVATE
  GEOPOSED_DRIVERS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  GEOPOSED_GPSD_LOGS="${PROJECT_SOURCE_DIR}/tests/data/gpsd")

if(GEOPOSED_BUILD_BENCHMARKS)
  add_executable(geoposed_nmea_bench nmea_decode_bench.cpp)
  target_link_libraries(geoposed_nmea_bench PRIVATE geoposed::nmea benchmark::benchmark)
endif()

geoposed_test(iio_driver_tests
  SOURCES iio_scan_test.cpp iio_imu_driver_test.cpp iio_hardware_test.cpp
  LIBS geoposed::drivers)

geoposed_test(v4l2_camera_tests
  SOURCES v4l2_camera_test.cpp v4l2_hardware_test.cpp
  LIBS geoposed::v4l2 opencv_imgcodecs)

if(GEOPOSED_BUILD_BENCHMARKS)
  add_executable(geoposed_v4l2_bench v4l2_bench.cpp)
  target_link_libraries(geoposed_v4l2_bench PRIVATE geoposed::v4l2 opencv_imgcodecs benchmark::benchmark)
endif()
