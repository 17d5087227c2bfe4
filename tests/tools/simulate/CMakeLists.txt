geoposed_test(simulate_tests
  SOURCES imu_test.cpp camera_test.cpp gnss_test.cpp mag_pps_test.cpp scenario_test.cpp
          determinism_test.cpp device_profile_test.cpp
          test_scenarios.cpp
  LIBS nlohmann_json::nlohmann_json geoposed::simulate geoposed::nmea geoposed::core geoposed::images opencv_core opencv_imgproc opencv_calib3d
       opencv_video opencv_imgcodecs)
geoposed_test(simulate_cli_tests SOURCES simulate_cli_test.cpp LIBS nlohmann_json::nlohmann_json)

if(GEOPOSED_BUILD_BENCHMARKS)
  # Not a test: `build/tests/tools/simulate/render_bench` (figures in docs/BENCHMARKS.md).
  add_executable(render_bench render_bench.cpp test_scenarios.cpp)
  target_link_libraries(render_bench PRIVATE geoposed::simulate benchmark::benchmark opencv_imgcodecs)
endif()
