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
  src/tum_checked.cpp
  src/pairs.cpp
  src/markdown.cpp
  src/plots.cpp
  src/child_process.cpp
  src/colmap_model.cpp
)
add_library(geoposed::bench ALIAS geoposed_bench)
target_include_directories(geoposed_bench PUBLIC include)
target_link_libraries(geoposed_bench
  PUBLIC geoposed::core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE geoposed::fusion fmt::fmt)  # fusion: chi-square quantiles

# The plot script is embedded in the executable (written next to the plot data at run
# time), so that an installed geoposed needs no data files.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/plot_bench.py GEOPOSED_PLOT_SCRIPT)
configure_file(src/plot_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/plot_script.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS plot_bench.py)
target_include_directories(geoposed_bench PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
