# geoposed_service: the publishing half of the daemon: Publisher (the pipeline's entry)
# composed of a protocol-agnostic Transport (listening sockets, epoll loop, client
# write queues, limits; hand-over queue) and one session type per protocol (pose
# socket, gpsd endpoint); sd_notify (Notifier), gpsd report generation, the service
# configuration. See docs/service.md.
add_library(geoposed_service STATIC
  src/publisher.cpp
  src/transport.cpp
  src/listen_sockets.cpp
  src/write_queue.cpp
  src/pose_protocol.cpp
  src/gpsd_protocol.cpp
  src/gpsd_requests.cpp
  src/notifier.cpp
  src/gpsd_reports.cpp
  src/config.cpp
  src/logging.cpp
)
add_library(geoposed::service ALIAS geoposed_service)
target_include_directories(geoposed_service PUBLIC include)
target_link_libraries(geoposed_service
  PUBLIC geoposed::proto geoposed::core geoposed::nmea Threads::Threads
  PRIVATE geoposed::options PkgConfig::SYSTEMD yaml-cpp spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
