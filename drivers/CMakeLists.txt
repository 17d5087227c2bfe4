# drivers: see docs/architecture.md and docs/gnss.md.
#
# geoposed::nmea     NMEA parser, epoch assembler, covariance and clock model, TPV JSON:
#                    pure code without OS dependencies, shared by the live driver,
#                    `geoposed gnss decode` and replay.
# geoposed::drivers  the devices: serial port (termios), PPS (libgpiod), GnssDriver thread,
#                    IIO IMU/magnetometer (IioImuDriver thread).
add_library(geoposed_nmea
  src/nmea/parser.cpp
  src/nmea/epoch_assembler.cpp
  src/nmea/geoid.cpp
  src/nmea/tpv_json.cpp
  src/nmea/writer.cpp
  src/gnss_covariance.cpp
  src/clock_model.cpp
)
add_library(geoposed::nmea ALIAS geoposed_nmea)
target_include_directories(geoposed_nmea PUBLIC include)
target_link_libraries(geoposed_nmea PUBLIC geoposed::core PRIVATE fmt::fmt PROJ::proj)

add_library(geoposed_drivers
  src/serial_port.cpp
  src/gpiod_pps_source.cpp
  src/gnss_driver.cpp
  src/iio_scan.cpp
  src/iio_imu_driver.cpp
)
add_library(geoposed::drivers ALIAS geoposed_drivers)
target_include_directories(geoposed_drivers PUBLIC include)
target_link_libraries(geoposed_drivers
  PUBLIC geoposed::nmea Threads::Threads
  PRIVATE PkgConfig::GPIOD spdlog::spdlog fmt::fmt)

# geoposed::v4l2  the V4L2 camera: system-call layer, mmap streaming, pixel formats (OpenCV
#                 decodes YUYV and MJPEG), the reconnecting camera and its thread. Apart
#                 from geoposed::drivers so that the other drivers stay free of OpenCV.
add_library(geoposed_v4l2
  src/v4l2/syscalls.cpp
  src/v4l2/pixel_format.cpp
  src/v4l2/stream.cpp
  src/v4l2/camera.cpp
  src/v4l2/camera_driver.cpp
)
add_library(geoposed::v4l2 ALIAS geoposed_v4l2)
target_include_directories(geoposed_v4l2 PUBLIC include)
target_link_libraries(geoposed_v4l2
  PUBLIC geoposed::core opencv_core Threads::Threads
  PRIVATE opencv_imgproc opencv_imgcodecs spdlog::spdlog fmt::fmt)
