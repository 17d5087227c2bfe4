# The fake pipeline used by the process tests (not installed).
add_executable(fake_publisher fake_publisher.cpp)
target_link_libraries(fake_publisher PRIVATE geoposed::service geoposed::core CLI11::CLI11 spdlog::spdlog geoposed::options)

add_library(geoposed_service_test_support STATIC child.cpp)
target_link_libraries(geoposed_service_test_support PUBLIC geoposed::options)
target_include_directories(geoposed_service_test_support PUBLIC .)

geoposed_test(service_process_tests SOURCES service_process_test.cpp
  LIBS geoposed::client geoposed::core geoposed_service_test_support)
target_compile_definitions(service_process_tests PRIVATE
  FAKE_PUBLISHER_BINARY="$<TARGET_FILE:fake_publisher>")
add_dependencies(service_process_tests fake_publisher)

geoposed_test(gpsd_clients_tests SOURCES gpsd_clients_test.cpp
  LIBS geoposed::service geoposed::core nlohmann_json::nlohmann_json geoposed_service_test_support)
target_compile_definitions(gpsd_clients_tests PRIVATE
  FAKE_PUBLISHER_BINARY="$<TARGET_FILE:fake_publisher>")
add_dependencies(gpsd_clients_tests fake_publisher)

geoposed_test(service_tests SOURCES publisher_test.cpp publisher_clients_test.cpp
  gpsd_reports_test.cpp config_test.cpp logging_test.cpp
  LIBS geoposed::service geoposed::nmea geoposed::client geoposed::core nlohmann_json::nlohmann_json
  spdlog::spdlog)  # the compiled spdlog the library logs through (logging_test sets its logger)
target_compile_definitions(service_tests PRIVATE
  GEOPOSED_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/systemd/geoposed.yaml")

geoposed_test(systemd_unit_tests SOURCES systemd_units_test.cpp udev_rule_test.cpp
  LIBS geoposed::drivers)
target_include_directories(systemd_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../drivers)
target_compile_definitions(systemd_unit_tests PRIVATE
  GEOPOSED_SYSTEMD_DIR="${PROJECT_BINARY_DIR}/systemd"  # the units as configured for the prefix
  GEOPOSED_UDEV_RULE="${PROJECT_SOURCE_DIR}/systemd/60-geoposed-iio.rules"
  GEOPOSED_SYSUSERS="${PROJECT_SOURCE_DIR}/systemd/geoposed.sysusers"
  GEOPOSED_UDEV_RUN_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/udev_rule_run.sh"
  GEOPOSED_INSTALLED_BINARY="${CMAKE_INSTALL_FULL_BINDIR}/geoposed"
  GEOPOSED_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/systemd/geoposed.yaml")

# Benchmark program (figures for docs/BENCHMARKS.md; not run by ctest).
add_executable(service_latency_bench latency_bench.cpp)
target_link_libraries(service_latency_bench PRIVATE geoposed::service geoposed::client
  geoposed_test_support CLI11::CLI11 geoposed::options)

geoposed_test(python_client_tests SOURCES python_client_test.cpp
  LIBS geoposed_service_test_support)
target_compile_definitions(python_client_tests PRIVATE
  FAKE_PUBLISHER_BINARY="$<TARGET_FILE:fake_publisher>"
  GEOPOSED_PROTO_DIR="${PROJECT_SOURCE_DIR}/proto")
add_dependencies(python_client_tests fake_publisher)

# Issue 6's acceptance test with the real daemon (geoposed replay under
# systemd-socket-activate; gpspipe against replay --gpsd).
geoposed_test(replay_service_tests SOURCES replay_service_test.cpp
  LIBS geoposed::client geoposed::core nlohmann_json::nlohmann_json geoposed_service_test_support)

# Pipeline latency benchmark (figures for docs/BENCHMARKS.md; not run by ctest): the
# real daemon (geoposed replay --latency-trace) and 16 clients.
add_executable(pipeline_latency_bench pipeline_latency_bench.cpp)
target_link_libraries(pipeline_latency_bench PRIVATE geoposed::client geoposed::core
  geoposed_test_support geoposed_service_test_support CLI11::CLI11 geoposed::options)

# The publisher's parts alone (no pipeline): the transport with a trivial echo
# protocol, the write queue, the gpsd request parser, and each protocol's sessions on
# a RecordingLink (no sockets).
geoposed_test(service_transport_tests SOURCES transport_test.cpp write_queue_test.cpp
  gpsd_requests_test.cpp gpsd_protocol_test.cpp pose_protocol_test.cpp
  LIBS geoposed::service geoposed::proto geoposed::core nlohmann_json::nlohmann_json)
