add_subdirectory(pipeline)
add_subdirectory(recorder)

# The executables: `geoposed` (service and tools, one subcommand each) and `geoposectl`.
#
# Each subcommand lives in src/commands/<name>.cpp and registers itself from main.cpp;
# the command code only parses options and calls the libraries below it.
add_subdirectory(service)
add_subdirectory(app)

# Conventions shared by both executables (exit status, usage errors, progress lines).
add_library(geoposed_cli STATIC src/cli/conventions.cpp src/cli/progress.cpp)
target_include_directories(geoposed_cli PUBLIC src)
target_link_libraries(geoposed_cli PUBLIC CLI11::CLI11 PRIVATE geoposed::options)

add_library(geoposed_commands STATIC
  src/commands/session_info.cpp
  src/commands/gnss_decode.cpp
  src/commands/bench.cpp
  src/commands/simulate.cpp
  src/commands/replay.cpp
  src/commands/replay_progress.cpp
  src/commands/refine.cpp
  src/commands/run.cpp
  src/commands/record.cpp
  src/commands/magnetic.cpp
  src/commands/calibrate.cpp
  src/commands/export.cpp
)
target_include_directories(geoposed_commands PUBLIC src)
target_link_libraries(geoposed_commands
  PUBLIC geoposed::core geoposed::bench geoposed::simulate geoposed_cli CLI11::CLI11
         nlohmann_json::nlohmann_json
  PRIVATE geoposed::app geoposed::nmea geoposed::drivers geoposed::pipeline geoposed::service
          geoposed::calib geoposed::export opencv_imgcodecs spdlog::spdlog fmt::fmt yaml-cpp)
target_compile_definitions(geoposed_commands PUBLIC GEOPOSED_VERSION="${PROJECT_VERSION}")

add_executable(geoposed src/main.cpp)
target_link_libraries(geoposed PRIVATE geoposed_commands spdlog::spdlog)

add_executable(geoposectl src/geoposectl.cpp)
target_link_libraries(geoposectl PRIVATE geoposed::options geoposed::client geoposed_cli CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(geoposectl PRIVATE GEOPOSED_VERSION="${PROJECT_VERSION}")

install(TARGETS geoposed geoposectl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
