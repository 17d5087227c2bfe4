cmake_minimum_required(VERSION 3.25)
project(geoposed VERSION 0.1.0 LANGUAGES CXX)

# geoposed: globally registered 6-DoF camera pose from camera, GNSS and IMU.
#
# Module graph (nothing points up):
#   core                       time, samples, geodesy, calibration, session I/O
#   drivers  fusion  slam      above core, independent of each other
#   proto                      wire protocol (depends on core only)
#   daemon                     wires everything: the `geoposed` and `geoposectl` executables
#   tools                      simulate, bench (used by the daemon's CLI)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(GEOPOSED_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GEOPOSED_BUILD_TESTS "Build the test suite" ON)
option(GEOPOSED_BUILD_BENCHMARKS "Build the Google Benchmark microbenchmarks" ON)
option(GEOPOSED_FUZZ "Build the fuzz harnesses with libFuzzer (clang; scripts/fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake /usr/share/cmake/geographiclib)
include(GeoposedOptions)
include(GeoposedDependencies)
include(GNUInstallDirs)

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(fusion)
add_subdirectory(slam)
add_subdirectory(proto)
add_subdirectory(tools)
add_subdirectory(daemon)
add_subdirectory(systemd)
include(Packaging)

if(GEOPOSED_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
