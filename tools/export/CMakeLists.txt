# geoposed::export: a session written out for other tools (`geoposed export colmap`;
# docs/slam.md, "COLMAP export"). Reads the session with core's reader and the drivers'
# NMEA epoch assembler; no OpenCV (the images are copied as they are).
add_library(geoposed_export src/colmap_export.cpp)
add_library(geoposed::export ALIAS geoposed_export)
target_include_directories(geoposed_export PUBLIC include)
target_link_libraries(geoposed_export
  PUBLIC geoposed::core geoposed::options
  PRIVATE geoposed::nmea fmt::fmt)
