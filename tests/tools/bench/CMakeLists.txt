add_library(geoposed_bench_test_support STATIC synthetic.cpp)
target_include_directories(geoposed_bench_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(geoposed_bench_test_support PUBLIC geoposed::bench geoposed::core geoposed_test_support)

geoposed_test(bench_tests
  SOURCES nees_band_test.cpp association_test.cpp alignment_test.cpp metrics_test.cpp
          nees_test.cpp result_files_test.cpp evaluate_test.cpp batch_test.cpp
          pairs_test.cpp
  LIBS geoposed_bench_test_support geoposed::bench geoposed::fusion)
geoposed_test(bench_cli_tests
  SOURCES bench_cli_test.cpp bench_pairs_cli_test.cpp colmap_model_test.cpp
  LIBS geoposed_bench_test_support geoposed::bench nlohmann_json::nlohmann_json)
geoposed_test(fusion_targets_tests
  SOURCES fusion_targets_test.cpp
  LIBS nlohmann_json::nlohmann_json)
