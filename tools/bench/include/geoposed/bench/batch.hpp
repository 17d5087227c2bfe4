#pragma once
// Batch benchmark: for each scenario, device profile and seed, `geoposed simulate` then
// `geoposed replay` as child processes, then evaluate_run; per scenario and profile,
// aggregates over the seeds (mean metrics, filter/GNSS-only ATE ratios, Monte-Carlo
// average NEES with its N-run band, target pass/fail).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/bench/evaluate.hpp"
#include "geoposed/bench/nees_band.hpp"

namespace geoposed::bench {

/// Parses "1-20", "3", "1,4,7-9" into seeds in the given order. Throws
/// std::invalid_argument naming the bad part.
std::vector<std::uint64_t> parse_seeds(const std::string& text);

/// Optional thresholds, applied to the per-scenario mean over seeds of the filter
/// trajectory's metrics (and of the real-time factor).
struct Thresholds {
  std::optional<double> max_ate_m;     ///< filter ATE position RMSE
  std::optional<double> max_tilt_deg;  ///< filter roll/pitch (tilt) error RMS
  std::optional<double> max_yaw_deg;   ///< filter yaw error RMS
  std::optional<double> min_real_time_factor;
};

/// A step of a batch, as BatchOptions::on_step reports it.
struct BatchStep {
  std::size_t run = 0, runs = 0;  ///< run index (0-based) of `runs` (scenarios x seeds)
  std::string scenario;
  std::uint64_t seed = 0;
  std::string what;  ///< "simulate", "replay" or "evaluate"
};

struct BatchOptions {
  std::vector<std::string> scenarios;
  /// Device profiles passed to simulate as --profile; empty: the scenarios' own sensors.
  std::vector<std::string> profiles;
  std::vector<std::uint64_t> seeds;
  std::optional<double> duration_s;  ///< passed to simulate as --duration
  bool no_slam = false;              ///< passed to replay
  /// Passed to replay as --config (the service's configuration file, e.g. its fusion: section).
  std::filesystem::path config;
  bool no_camera = false;            ///< passed to simulate (no images: fusion-only runs)
  double pose_rate_hz = 0;           ///< passed to replay as --pose-rate when > 0
  std::filesystem::path work_dir;    ///< sessions go to WORK/<scenario>[-<profile>]-<seed>
  std::filesystem::path executable;  ///< the geoposed executable to run
  EvaluateOptions evaluate;
  Thresholds thresholds;
  std::ostream* progress = nullptr;  ///< a line per failed run (with the reason), when given
  /// Called as each step of each run starts (for a command's progress lines).
  std::function<void(const BatchStep&)> on_step;
};

/// One scenario/profile/seed: what ran and what it measured.
struct RunRecord {
  std::string scenario;
  std::string profile;  ///< empty: the scenario's own sensors
  std::uint64_t seed = 0;
  std::filesystem::path session, result_dir;
  bool ok = false;
  std::string error;  ///< why the run failed (child exit status and its log, or input error)
  std::optional<RunReport> report;
  /// The session's drawn device (state_groundtruth_estimate0/device.json), or null.
  nlohmann::json device;
};

/// The N-run (Monte-Carlo) average NEES of one d-dof error.
struct AverageNees {
  std::size_t dof = 0;
  std::size_t runs = 0;  ///< runs that contributed (N)
  /// ANEES = (1/N) sum over runs of each run's mean NEES over its rows.
  double anees = 0;
  Band band;  ///< chi2inv([0.025, 0.975], N d) / N
  bool in_band = false;
  /// Bar-Shalom's per-step form: at each timestamp present in all N runs, the average
  /// over runs; the fraction of those steps inside the band.
  std::size_t common_steps = 0;
  double fraction_steps_in_band = 0;  ///< NaN when common_steps == 0
};

struct MeanMetric {
  std::string name;  ///< e.g. "filter.ate.position.rmse_m"
  double mean = 0;   ///< over the runs that have it
  std::size_t runs = 0;
};

/// A target and whether it is met. `evaluated` is false when the data for it are absent.
struct TargetResult {
  std::string name;
  std::string requirement;  ///< human-readable, e.g. "in [5.13, 7.01]"
  double value = 0;
  bool evaluated = false;
  bool pass = false;
};

/// Filter ATE RMSE / GNSS-only ATE RMSE over the runs that have both.
struct AteRatio {
  std::size_t runs = 0;
  double mean = 0, max = 0;         ///< NaN when runs == 0
  std::size_t worse_than_gnss = 0;  ///< runs with ratio > 1
};

struct ScenarioAggregate {
  std::string scenario;
  std::string profile;  ///< empty: the scenario's own sensors
  std::size_t runs = 0, runs_ok = 0;
  std::vector<MeanMetric> means;
  AteRatio ate_ratio;
  std::vector<AverageNees> nees;        ///< 3 (position), 3 (orientation), 6 (pose), 15 (full)
  std::vector<std::string> nees_names;  ///< "position", "orientation", "pose", "full"
  /// Pooled over all runs' rows: fraction with position NEES < chi2inv(0.95, 3).
  std::size_t coverage_rows = 0;
  double coverage95 = 0;
  std::vector<TargetResult> targets;
};

struct BatchReport {
  BatchOptions options;
  std::vector<RunRecord> runs;
  std::vector<ScenarioAggregate> scenarios;
  bool all_runs_ok() const;
  bool all_targets_pass() const;  ///< every evaluated target passes
};

/// Aggregates the runs of one scenario and profile (other records are ignored).
ScenarioAggregate aggregate_scenario(const std::string& scenario, const std::string& profile,
                                     const std::vector<RunRecord>& runs,
                                     const Thresholds& thresholds);
/// The same for the scenario's own sensors (profile "").
ScenarioAggregate aggregate_scenario(const std::string& scenario,
                                     const std::vector<RunRecord>& runs,
                                     const Thresholds& thresholds);

/// Runs the whole batch. Failures of single runs are recorded, not thrown.
BatchReport run_batch(const BatchOptions& options);

}  // namespace geoposed::bench
