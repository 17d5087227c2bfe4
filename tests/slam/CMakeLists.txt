# One test executable per SLAM part (see slam/CMakeLists.txt).
geoposed_test(slam_geometry_tests
  SOURCES geometry_test.cpp
  LIBS geoposed::slam)
