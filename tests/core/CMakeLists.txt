geoposed_test(core_tests
  SOURCES time_test.cpp pose_test.cpp geodesy_test.cpp session_reader_test.cpp
          session_writer_test.cpp tum_test.cpp magnetic_model_test.cpp
  LIBS geoposed::core geoposed::images)
target_compile_definitions(core_tests PRIVATE
  GEOPOSED_WMM2025_COF_PATH="${PROJECT_SOURCE_DIR}/core/data/WMM2025.COF")
