# geoposed::images: the camera images of a session (PNG files via OpenCV imgcodecs).
# Apart from core so that core, and everything above it that does not handle images
# (fusion, drivers, proto, the daemon), neither includes nor links OpenCV.
add_library(geoposed_images src/session_images.cpp)
add_library(geoposed::images ALIAS geoposed_images)
target_include_directories(geoposed_images PUBLIC include)
target_link_libraries(geoposed_images
  PUBLIC geoposed::core opencv_core
  PRIVATE geoposed::options opencv_imgcodecs)
