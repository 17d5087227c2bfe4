geoposed_test(cli_tests SOURCES session_info_cli_test.cpp replay_cli_test.cpp
  replay_config_cli_test.cpp replay_status_cli_test.cpp replay_slam_service_test.cpp
  cli_conventions_test.cpp magnetic_cli_test.cpp
  LIBS geoposed::core nlohmann_json::nlohmann_json geoposed_service_test_support)
geoposed_test(pipeline_tests SOURCES bounded_queue_test.cpp pacer_test.cpp pipeline_config_test.cpp
  live_pipeline_test.cpp replay_outputs_test.cpp slam_feedback_test.cpp
  LIBS geoposed::pipeline geoposed::app fmt::fmt)
target_compile_definitions(pipeline_tests PRIVATE
  GEOPOSED_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/systemd/geoposed.yaml")
add_subdirectory(service)

# SLAM in the live pipeline (issues 12, 14): frames with their images through LivePipeline's
# SLAM thread; equal to replay's camera_live.tum without drops; a slow SLAM drops frames
# while the filter's output is unchanged; feedback applied live.
geoposed_test(live_slam_tests SOURCES live_slam_test.cpp
  LIBS geoposed::pipeline geoposed::simulate geoposed::images opencv_core)
# Benchmark program (docs/BENCHMARKS.md, "Live SLAM thread"; not run by ctest): a session
# paced into LivePipeline with SLAM, frames processed vs dropped and SLAM's time per frame.
add_executable(live_slam_bench live_slam_bench.cpp)
target_link_libraries(live_slam_bench PRIVATE geoposed::pipeline geoposed::images opencv_core
  CLI11::CLI11 nlohmann_json::nlohmann_json)

# `geoposed calibrate camera` on OpenCV's sample views (opencv-doc), its camchain read back.
geoposed_test(calibrate_cli_tests SOURCES calibrate_cli_test.cpp
  LIBS geoposed::app geoposed::core nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen)

# daemon/recorder: SessionRecorder's flush cadence, image order, origin and write errors.
geoposed_test(recorder_tests SOURCES session_recorder_test.cpp
  LIBS geoposed::recorder geoposed::images opencv_core)
if(GEOPOSED_BUILD_BENCHMARKS)  # the writer thread's cost per row, frame and flush (not in ctest)
  add_executable(recorder_bench recorder_bench.cpp)
  target_link_libraries(recorder_bench PRIVATE geoposed::recorder geoposed_test_support
    opencv_core benchmark::benchmark)
endif()

# The progress-line helper of the commands (daemon/src/cli), on an injected clock.
geoposed_test(progress_tests SOURCES progress_test.cpp LIBS geoposed_cli)

# `geoposed run` as a process on fake devices (a pty, fake IIO trees with FIFOs).
geoposed_test(run_process_tests SOURCES run_process_test.cpp
  LIBS geoposed::core nlohmann_json::nlohmann_json geoposed_service_test_support util)
target_include_directories(run_process_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../drivers)

# Publisher::set_limits, as `geoposed run` applies it on SIGHUP.
geoposed_test(publisher_limits_tests SOURCES publisher_limits_test.cpp
  LIBS geoposed::service geoposed::core)

# Benchmark program (figures for docs/BENCHMARKS.md; not run by ctest): live latency of
# `geoposed run` from an IIO record written to a client holding the fused pose.
add_executable(run_latency_bench run_latency_bench.cpp)
target_link_libraries(run_latency_bench PRIVATE geoposed::client geoposed::core
  geoposed_service_test_support geoposed_test_support CLI11::CLI11 util)
target_include_directories(run_latency_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../drivers)

# daemon/app: the one configuration loader, SIGHUP reloads, the status provider of run
# and replay, run's recorder (ServiceRecorder).
geoposed_test(app_tests SOURCES app/configuration_test.cpp app/reload_test.cpp
  app/status_test.cpp app/calibration_store_test.cpp app/service_recorder_test.cpp
  app/arrival_order_test.cpp
  LIBS geoposed::app geoposed::simulate nlohmann_json::nlohmann_json opencv_core)
target_compile_definitions(app_tests PRIVATE
  GEOPOSED_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/systemd/geoposed.yaml")

# Fault injection end to end (issue 16): `geoposed run` with devices unplugged, flooded,
# reset, and hostile clients beside a well-behaved one. ctest -L fault.
add_executable(fault_process_tests fault_process_test.cpp)
target_link_libraries(fault_process_tests PRIVATE geoposed::client geoposed::core
  nlohmann_json::nlohmann_json geoposed_service_test_support util geoposed_test_support
  GTest::gtest_main)
target_include_directories(fault_process_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../drivers)
gtest_discover_tests(fault_process_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS fault)

# `geoposed record` end to end on FaultRig's devices (issue 14): counts equal what was
# fed, the recording replays, SIGKILL at 20 random moments loses at most 1 s; the service's
# recorder (run + geoposectl record): live and replayed filter tracks agree. ctest -L record.
add_executable(record_process_tests record_process_test.cpp)
target_link_libraries(record_process_tests PRIVATE geoposed::core geoposed::client nlohmann_json::nlohmann_json
  geoposed_service_test_support util geoposed_test_support GTest::gtest_main)
target_include_directories(record_process_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../drivers)
gtest_discover_tests(record_process_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS record)

# geoposed refine (issue 13): the real executable on a short simulated walk.
geoposed_test(refine_cli_tests SOURCES refine_cli_test.cpp
  LIBS geoposed::bench geoposed::core nlohmann_json::nlohmann_json)
