# geoposed::app: what the commands wire from the libraries below: the configuration file
# read once and split into the modules' sections, the live service (`geoposed run`), the
# status provider of run and replay, the pipeline-to-publisher sink, signal handling.
add_library(geoposed_app STATIC
  src/configuration.cpp
  src/reload.cpp
  src/status_reporter.cpp
  src/periodic_status.cpp
  src/calibration_store.cpp
  src/calibration_keeper.cpp
  src/live_drivers.cpp
  src/live_service.cpp
  src/record_service.cpp
  src/service_recorder.cpp
)
add_library(geoposed::app ALIAS geoposed_app)
target_include_directories(geoposed_app PUBLIC include)
target_link_libraries(geoposed_app
  PUBLIC geoposed::core geoposed::pipeline geoposed::service geoposed::recorder Threads::Threads
  PRIVATE geoposed::drivers geoposed::v4l2 geoposed::nmea spdlog::spdlog fmt::fmt yaml-cpp
    nlohmann_json::nlohmann_json)
