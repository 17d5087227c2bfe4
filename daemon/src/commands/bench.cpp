// `geoposed bench`: accuracy of a replay against the session's ground truth
// (docs/bench.md). Either one SESSION + RESULT_DIR, or a batch of scenarios x seeds that
// it simulates and replays itself.

#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "cli/conventions.hpp"
#include "cli/progress.hpp"
#include "commands.hpp"
#include "geoposed/bench/batch.hpp"
#include "geoposed/bench/colmap_model.hpp"
#include "geoposed/bench/markdown.hpp"
#include "geoposed/bench/pairs.hpp"
#include "geoposed/bench/plots.hpp"
#include "geoposed/bench/report.hpp"
#include "geoposed/bench/tum_checked.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/simulate/device_profile.hpp"

namespace geoposed::commands {
namespace {

namespace fs = std::filesystem;
using namespace geoposed::bench;

struct BenchArgs {
  std::string session, result_dir;
  std::string align = "none";
  std::string json_file;
  std::string format = "table";
  std::string rpe_distances = "10,50,100";
  double max_gap_ms = 50.0;
  bool camera_timeshift = false;
  std::string markdown_file;
  std::string plots_dir;
  // two TUM files
  std::string estimate, reference;
  double max_diff_s = 0.01;
  bool pairs_from_reference = false;
  // batch
  std::string scenarios, profiles, seeds = "1";
  std::optional<double> duration;
  bool no_slam = false;
  bool no_camera = false;
  std::string config;
  std::optional<double> pose_rate;
  std::string work_dir;
  std::string executable;
  std::optional<double> max_ate_m, max_tilt_deg, max_yaw_deg, min_rtf;
  bool check = false;
  bool quiet = false;
};

/// Batch progress lines: the current step of the current run, printed once a second
/// by a thread of its own (a step runs a child process for many seconds), when
/// cli::Progress is enabled. on_step is called by the batch on the calling thread.
class BatchProgress {
 public:
  explicit BatchProgress(bool enabled) : progress_("geoposed bench", enabled, std::cerr) {
    if (enabled) thread_ = std::thread([this] { loop(); });
  }
  ~BatchProgress() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  void on_step(const BatchStep& s) {
    std::lock_guard lock(mutex_);
    step_ = s;
    step_started_ns_ = progress_.elapsed_ns();
  }

 private:
  void loop() {
    std::unique_lock lock(mutex_);
    while (!done_) {
      wake_.wait_for(lock, std::chrono::milliseconds(100));
      if (done_ || step_.runs == 0) continue;
      progress_.tick([&] {
        return fmt::format("run {} of {} ({} seed {}): {} for {}, {} elapsed", step_.run + 1,
                           step_.runs, step_.scenario, step_.seed, step_.what,
                           cli::format_duration((progress_.elapsed_ns() - step_started_ns_) * 1e-9),
                           cli::format_duration(progress_.elapsed_ns() * 1e-9));
      });
    }
  }

  cli::Progress progress_;  // used on the thread only (and elapsed_ns under the mutex)
  std::mutex mutex_;
  std::condition_variable wake_;
  BatchStep step_;
  std::int64_t step_started_ns_ = 0;
  bool done_ = false;
  std::thread thread_;
};

std::vector<double> parse_distances(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    std::size_t used = 0;
    double d = 0;
    try {
      d = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != part.size() || !(d > 0) || !std::isfinite(d))
      throw CLI::ValidationError("--rpe-distances",
                                 "'" + part + "' is not a positive distance in metres");
    out.push_back(d);
  }
  if (out.empty()) throw CLI::ValidationError("--rpe-distances", "no distances given");
  return out;
}

void write_file(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw InputError(file, "cannot write");
}

/// The Markdown report's file: --markdown FILE, else beside --json F as F's stem + ".md"
/// (bench.json -> bench.md), else none.
fs::path markdown_path(const BenchArgs& a) {
  if (!a.markdown_file.empty()) return a.markdown_file;
  if (a.json_file.empty()) return {};
  fs::path p(a.json_file);
  return p.replace_extension(".md");
}

/// Writes the JSON, the Markdown and the plots, and prints the report. A report whose
/// plots could not be drawn is still complete: that is said on stderr, not an error.
template <typename Report>
void emit(const Report& report, const BenchArgs& a) {
  const nlohmann::ordered_json j = to_json(report);
  if (!a.json_file.empty()) write_file(a.json_file, j.dump(2) + "\n");
  if (const fs::path md = markdown_path(a); !md.empty()) {
    if (!a.json_file.empty() && fs::path(a.json_file) == md)
      throw InputError(md, "the Markdown report would overwrite the JSON report; give --markdown");
    write_file(md, format_markdown(report));
  }
  if (a.format == "json")
    std::cout << j.dump(2) << '\n';
  else
    std::cout << format_table(report);
  if (!a.plots_dir.empty()) {
    write_plot_data(report, a.plots_dir);
    const PlotOutcome plots = render_plots(a.plots_dir);
    if (plots.ok) {
      if (a.format != "json")
        std::cout << "plots in " << a.plots_dir << ": " << fmt::format("{}", fmt::join(plots.pngs, ", "))
                  << '\n';
    } else {
      std::cerr << "geoposed bench: " << plots.message << '\n';
    }
  }
}

int run_pairs(const BenchArgs& a, const EvaluateOptions& eval) {
  if (a.estimate.empty() || a.reference.empty()) {
    std::cerr << "geoposed bench: give both --estimate EST.tum and --reference REF.tum\n";
    return 2;
  }
  if (!a.session.empty() || !a.scenarios.empty()) {
    std::cerr << "geoposed bench: --estimate/--reference compare two files; do not also give "
                 "SESSION or --scenarios\n";
    return 2;
  }
  PairsOptions p;
  p.alignment = eval.alignment;
  p.rpe_deltas_m = eval.rpe_distances_m;
  p.max_diff_ns = from_seconds(a.max_diff_s);
  p.pairs_from_reference = a.pairs_from_reference;
  const TumTrajectory est = read_tum_checked(a.estimate);
  const bool colmap = fs::is_directory(a.reference);
  const TumTrajectory ref = colmap ? read_colmap_model(a.reference) : read_tum_checked(a.reference);
  PairsReport report = evaluate_pairs(est, ref, p);
  if (colmap && p.alignment != AlignmentMethod::kSim3)
    report.notes.push_back("the reference is a COLMAP model, in its own frame and scale: "
                           "--align sim3 compares shapes");
  emit(report, a);
  return 0;
}

int run_bench(const BenchArgs& a) {
  try {
    EvaluateOptions eval;
    eval.alignment = *parse_alignment_method(a.align);  // validated by CLI11
    eval.rpe_distances_m = parse_distances(a.rpe_distances);
    eval.max_gap_ns = static_cast<DurationNs>(a.max_gap_ms * 1e6);
    eval.camera_timeshift = a.camera_timeshift;

    if (!a.estimate.empty() || !a.reference.empty()) return run_pairs(a, eval);
    if (a.scenarios.empty()) {
      if (a.session.empty() || a.result_dir.empty()) {
        std::cerr << "geoposed bench: give SESSION and RESULT_DIR, or --scenarios (see --help)\n";
        return 2;
      }
      const RunReport report = evaluate_run(a.session, a.result_dir, eval);
      emit(report, a);
      return 0;
    }
    if (!a.session.empty()) {
      std::cerr << "geoposed bench: --scenarios runs its own sessions; do not also give SESSION\n";
      return 2;
    }
    BatchOptions b;
    std::set<std::string> seen;
    std::stringstream ss(a.scenarios);
    std::string s;
    while (std::getline(ss, s, ',')) {
      if (s.empty() ||
          s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                              "0123456789_.-") != std::string::npos ||
          s.front() == '.') {
        std::cerr << "geoposed bench: --scenarios: '" << s
                  << "' is not a scenario name (letters, digits, '_', '-', '.')\n";
        return 2;
      }
      if (seen.insert(s).second) b.scenarios.push_back(s);
    }
    std::set<std::string> seen_profiles;
    std::stringstream ps(a.profiles);
    while (!a.profiles.empty() && std::getline(ps, s, ',')) {
      try {
        geoposed::simulate::find_device_profile(s);
      } catch (const std::invalid_argument& e) {
        std::cerr << "geoposed bench: --profiles: " << e.what() << '\n';
        return 2;
      }
      if (seen_profiles.insert(s).second) b.profiles.push_back(s);
    }
    try {
      b.seeds = parse_seeds(a.seeds);
    } catch (const std::invalid_argument& e) {
      std::cerr << "geoposed bench: --seeds: " << e.what() << '\n';
      return 2;
    }
    b.duration_s = a.duration;
    b.no_slam = a.no_slam;
    b.config = a.config;
    b.no_camera = a.no_camera;
    // Without images filter.tum would have rows at GNSS fixes only, and an outage none.
    b.pose_rate_hz = a.pose_rate.value_or(a.no_camera ? 10.0 : 0.0);
    b.work_dir = a.work_dir.empty() ? fs::path("bench-work") : fs::path(a.work_dir);
    b.executable =
        a.executable.empty() ? fs::read_symlink("/proc/self/exe") : fs::path(a.executable);
    b.evaluate = eval;
    b.thresholds = {a.max_ate_m, a.max_tilt_deg, a.max_yaw_deg, a.min_rtf};
    b.progress = &std::cerr;  // failed runs
    BatchProgress progress(cli::progress_wanted(a.quiet));
    b.on_step = [&progress](const BatchStep& s) { progress.on_step(s); };
    const BatchReport report = run_batch(b);
    emit(report, a);
    if (!report.all_runs_ok()) return 1;
    if (a.check && !report.all_targets_pass()) return 3;
    return 0;
  } catch (const CLI::ValidationError& e) {  // an option's value (--rpe-distances)
    std::cerr << "geoposed bench: " << e.what() << "\nSee 'geoposed bench --help'.\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "geoposed bench: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

void register_bench(CLI::App& app, int& exit_code) {
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Accuracy benchmark: ATE, rotation errors, RPE, NEES and runtime of a replay against the "
      "session's ground truth, or any two TUM files as evo does (docs/bench.md)");
  cmd->footer(
      "Single run:  geoposed bench SESSION RESULT_DIR [--align posyaw] [--json FILE]\n"
      "Two files:   geoposed bench --estimate EST.tum --reference REF.tum [--align se3|sim3]\n"
      "             [--max-diff 0.01] [--rpe-distances 1] (as evo_ape / evo_rpe --delta_unit m)\n"
      "Batch:       geoposed bench --scenarios square-walk,canyon-outage --seeds 1-20 --work DIR\n"
      "             [--profiles raw-iio,phone,car]\n"
      "             (runs `simulate` and `replay` for each scenario, profile and seed, then\n"
      "             aggregates per scenario and profile)\n"
      "Exit status: 0 ok; 1 bad input or a failed run; 2 bad usage; 3 a target failed (--check).");
  auto a = std::make_shared<BenchArgs>();
  cmd->add_option("SESSION", a->session, "Session directory with ground truth");
  cmd->add_option("RESULT_DIR", a->result_dir,
                  "A replay's --out directory (filter.tum, camera.tum, keyframes.tum, gnss.tum, "
                  "filter_cov.csv, summary.json; any may be absent)");
  cmd->add_option("--align", a->align,
                  "Alignment before ATE: none (default; output is geo-referenced), posyaw "
                  "(4-DoF), se3, sim3 (Umeyama)")
      ->check(CLI::IsMember({"none", "posyaw", "se3", "sim3"}));
  cmd->add_option("--json", a->json_file,
                  "Also write the JSON report to FILE, and the Markdown report beside it (FILE's "
                  "stem + .md: bench.json -> bench.md)");
  cmd->add_option("--markdown", a->markdown_file,
                  "Write the Markdown report to FILE (instead of beside --json)");
  cmd->add_option("--plots", a->plots_dir,
                  "Write PNG plots and their CSV data to DIR (needs /usr/bin/python3 with "
                  "python3-matplotlib; without it the report still comes out)");
  auto* pairs = cmd->add_option_group("two files", "Any two TUM files, as evo does");
  pairs->add_option("--estimate", a->estimate, "The estimated trajectory (TUM file)");
  pairs->add_option("--reference", a->reference,
                    "The reference trajectory: a TUM file, or a COLMAP sparse model folder "
                    "(images.txt/.bin: camera poses, stamped by image names <timestamp_ns>.png)");
  pairs
      ->add_option("--max-diff", a->max_diff_s,
                   "Largest time difference [s] of associated stamps (evo's --t_max_diff; "
                   "default 0.01)")
      ->check(CLI::Range(0.0, 1e6));
  pairs->add_flag("--pairs-from-reference", a->pairs_from_reference,
                  "RPE pairs chosen on the reference's path (evo's --pairs_from_reference); "
                  "default: on the aligned estimate's");
  cmd->add_option("--format", a->format, "What to print on stdout: table (default) or json")
      ->check(CLI::IsMember({"table", "json"}));
  cmd->add_option(
      "--rpe-distances", a->rpe_distances,
      "RPE windows of travelled distance in metres, comma separated (default 10,50,100)");
  cmd->add_option("--max-gap-ms", a->max_gap_ms,
                  "Truth samples further apart than this are not interpolated (default 50)")
      ->check(cli::positive_number());
  cmd->add_flag("--camera-timeshift", a->camera_timeshift,
                "camera.tum/keyframes.tum carry raw camera stamps: add timeshift_cam_imu");
  auto* batch = cmd->add_option_group("batch", "Batch mode");
  batch->add_option("--scenarios", a->scenarios, "Scenarios to simulate, comma separated");
  batch->add_option("--profiles", a->profiles,
                    "Device profiles, comma separated (raw-iio, phone, car, random): passed to "
                    "simulate as --profile; results per scenario and profile");
  batch->add_option("--seeds", a->seeds,
                    "Seeds: N, A-B, or a comma-separated list of those (default 1)");
  batch->add_option("--duration", a->duration, "Passed to simulate as --duration S")
      ->check(cli::positive_number());
  batch->add_flag("--no-slam", a->no_slam, "Passed to replay");
  batch
      ->add_option("--config", a->config,
                   "Passed to replay: the service's configuration file (e.g. its fusion: section)")
      ->check(CLI::ExistingFile);
  batch->add_flag("--no-camera", a->no_camera, "Passed to simulate: sessions without images");
  batch
      ->add_option("--pose-rate", a->pose_rate,
                   "Passed to replay: filter poses also at HZ (default 10 with --no-camera, "
                   "so that stretches without fixes are evaluated; else 0)")
      ->check(CLI::Range(0.0, 10000.0));
  batch->add_option("--work", a->work_dir, "Where sessions and outputs go (default ./bench-work)");
  batch->add_option("--geoposed", a->executable,
                    "The geoposed executable to run (default: this one, /proc/self/exe)");
  batch->add_option("--max-ate-m", a->max_ate_m, "Target: mean filter ATE RMSE <= M");
  batch->add_option("--max-tilt-deg", a->max_tilt_deg,
                    "Target: mean filter roll/pitch error RMS <= D");
  batch->add_option("--max-yaw-deg", a->max_yaw_deg, "Target: mean filter yaw error RMS <= D");
  batch->add_option("--min-rtf", a->min_rtf, "Target: mean real-time factor >= F");
  batch->add_flag("--check", a->check, "Exit 3 when an evaluated target fails");
  batch->add_flag("-q,--quiet", a->quiet,
                  "No progress lines (they go to stderr once a second when it is a terminal)");
  cmd->callback([a, &exit_code] { exit_code = run_bench(*a); });
}

}  // namespace geoposed::commands
