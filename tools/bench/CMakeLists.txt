# geoposed::bench: accuracy benchmark of a replay against a session's ground truth
# (docs/bench.md). Reads files only; batch mode runs `geoposed simulate` / `replay` as
# child processes.
add_library(geoposed_bench
  src/nees_band.cpp
  src/association.cpp
  src/alignment.cpp
  src/metrics.cpp
  src/result_files.cpp
  src/evaluate.cpp
  src/report.cpp
  src/batch.cpp
)
add_library(geoposed::bench ALIAS geoposed_bench)
target_include_directories(geoposed_bench PUBLIC include)
target_link_libraries(geoposed_bench
  PUBLIC geoposed::core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE geoposed::fusion fmt::fmt)  # fusion: chi-square quantiles
