# geoposed::core: time, samples, poses, geodesy, the magnetic model, calibration, session
# and TUM I/O.

# NOAA's WMM2025 coefficients, compiled in (magnetic_model.hpp; core/data/README.md).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/WMM2025.COF)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/WMM2025.COF GEOPOSED_WMM2025_COF)
configure_file(src/wmm2025_cof.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/wmm2025_cof.cpp @ONLY)

add_library(geoposed_core
  src/time.cpp
  src/samples.cpp
  src/pose.cpp
  src/error.cpp
  src/geodesy.cpp
  src/calibration.cpp
  src/camchain.cpp
  src/session.cpp
  src/yaml.cpp
  src/stream_rows.cpp
  src/session_reader.cpp
  src/session_writer.cpp
  src/tum.cpp
  src/magnetic_model.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/wmm2025_cof.cpp
)
add_library(geoposed::core ALIAS geoposed_core)
target_include_directories(geoposed_core PUBLIC include PRIVATE src)
target_link_libraries(geoposed_core
  PUBLIC geoposed::options Eigen3::Eigen
  PRIVATE GeographicLib::GeographicLib yaml-cpp fmt::fmt)

add_subdirectory(images)  # geoposed::images: session camera images (OpenCV), not in core
