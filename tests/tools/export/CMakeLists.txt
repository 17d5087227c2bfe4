# `geoposed export colmap` on a short simulated session (the real executable).
geoposed_test(export_tests SOURCES export_colmap_test.cpp
  LIBS geoposed::export geoposed::core nlohmann_json::nlohmann_json fmt::fmt)
