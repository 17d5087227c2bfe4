geoposed_test(core_tests
  SOURCES time_test.cpp pose_test.cpp geodesy_test.cpp session_reader_test.cpp
          session_writer_test.cpp tum_test.cpp
  LIBS geoposed::core geoposed::images)
