#pragma once
// `geoposed bench --plots DIR`: the data of a report as CSV files plus plot.json in DIR,
// then tools/bench/plot_bench.py (embedded in the executable, written to DIR) run with
// Debian's python3-matplotlib to draw the PNGs (docs/bench.md, "Plots"). The numbers are
// the report's; the script only draws.

#include <filesystem>
#include <string>
#include <vector>

#include "geoposed/bench/batch.hpp"
#include "geoposed/bench/evaluate.hpp"
#include "geoposed/bench/pairs.hpp"

namespace geoposed::bench {

/// Writes DIR/plot.json, the CSVs and DIR/plot_bench.py (DIR is created). Throws
/// InputError naming the file that cannot be written. The run's form re-reads the
/// session's ground truth and filter_cov.csv (for the top view and the 3-sigma envelope).
void write_plot_data(const PairsReport& report, const std::filesystem::path& dir);
void write_plot_data(const RunReport& report, const std::filesystem::path& dir);
void write_plot_data(const BatchReport& report, const std::filesystem::path& dir);

/// What running the script gave: `ok` with the PNGs written (names in DIR), or why not
/// (python3 missing, matplotlib missing, the script failed: its output is in
/// DIR/plot.log).
struct PlotOutcome {
  bool ok = false;
  std::string message;
  std::vector<std::string> pngs;
};

/// The interpreter: $GEOPOSED_PYTHON when set, else /usr/bin/python3.
std::filesystem::path plot_python();

/// Runs `PYTHON DIR/plot_bench.py DIR`, its stdout and stderr to DIR/plot.log.
PlotOutcome render_plots(const std::filesystem::path& dir,
                         const std::filesystem::path& python = plot_python());

}  // namespace geoposed::bench
