# geoposed::core: time, samples, poses, geodesy, calibration, session and TUM I/O.
add_library(geoposed_core
  src/time.cpp
  src/samples.cpp
  src/pose.cpp
  src/error.cpp
  src/geodesy.cpp
  src/calibration.cpp
  src/session.cpp
  src/yaml.cpp
  src/session_reader.cpp
  src/session_writer.cpp
  src/tum.cpp
)
add_library(geoposed::core ALIAS geoposed_core)
target_include_directories(geoposed_core PUBLIC include PRIVATE src)
target_link_libraries(geoposed_core
  PUBLIC geoposed::options Eigen3::Eigen
  PRIVATE GeographicLib::GeographicLib yaml-cpp fmt::fmt)

add_subdirectory(images)  # geoposed::images: session camera images (OpenCV), not in core
