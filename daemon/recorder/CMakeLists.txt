# geoposed::recorder: live samples into a session on disk (`geoposed record`):
# SessionRecorder (the plain, single-threaded writer logic: rows, images renamed into
# place, the flush cadence on an injected clock, the origin from the first fix) and
# Recording (its bounded queue and writer thread); RecordConfig (the configuration's
# `record:` section, for `geoposed run`).
add_library(geoposed_recorder STATIC
  src/session_recorder.cpp
  src/recording.cpp
  src/record_config.cpp
)
add_library(geoposed::recorder ALIAS geoposed_recorder)
target_include_directories(geoposed_recorder PUBLIC include)
target_link_libraries(geoposed_recorder
  PUBLIC geoposed::core geoposed::images geoposed::pipeline Threads::Threads
  PRIVATE geoposed::nmea spdlog::spdlog fmt::fmt)
