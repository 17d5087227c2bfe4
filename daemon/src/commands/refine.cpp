// `geoposed refine SESSION --out DIR`: the offline bundle-adjusted reference of a session
// (../shared/spec/cli.md; docs/refine.md).

#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli/progress.hpp"
#include "commands.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/pipeline/refine.hpp"

namespace geoposed::commands {
namespace {

struct RefineArgs {
  std::string session;
  std::string out;
  int covariance_stride = 1;
  bool quiet = false;
};

int run_refine_command(const RefineArgs& a) {
  cli::Progress progress("geoposed refine", cli::progress_wanted(a.quiet), std::cerr);
  pipeline::RefineOptions o;
  o.session = a.session;
  o.out = a.out;
  o.covariance_stride = a.covariance_stride;
  o.warn = [](const std::string& m) { std::cerr << "geoposed refine: warning: " << m << '\n'; };
  std::int64_t tracking_start_ns = 0;
  o.progress = [&](const std::string& step, std::size_t done, std::size_t total) {
    if (!progress.enabled()) return;
    if (total == 0) {  // a step without a count: said once, when it starts
      progress.print(step + " ...");
      return;
    }
    if (done == 1) tracking_start_ns = progress.elapsed_ns();
    progress.tick([&] {
      const double spent = 1e-9 * static_cast<double>(progress.elapsed_ns() - tracking_start_ns);
      const double eta = done > 0 ? spent * static_cast<double>(total - done) / static_cast<double>(done) : 0;
      return fmt::format("{}: frame {} of {} ({:.0f} %), ETA {}", step, done, total,
                         100.0 * static_cast<double>(done) / static_cast<double>(total),
                         cli::format_duration(eta));
    });
  };
  try {
    const pipeline::RefineSummary s = pipeline::run_refine(o);
    if (progress.enabled())
      progress.print(fmt::format("done: {} of {} frames registered, {} points, reprojection RMS "
                                 "{:.2f} px, {}",
                                 s.frames_registered, s.frames, s.points, s.reprojection_rms_px,
                                 cli::format_duration(s.wall_time_s)));
    return 0;
  } catch (const InputError& e) {
    std::cerr << "geoposed refine: " << e.what() << '\n';
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "geoposed refine: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

void register_refine(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RefineArgs>();
  CLI::App* cmd = app.add_subcommand(
      "refine",
      "Offline bundle adjustment of a whole session (every frame, GNSS anchors, IMU priors, "
      "loops): the bundle-adjusted reference");
  cmd->add_option("SESSION", args->session, "Session directory")->required();
  cmd->add_option("--out", args->out,
                  "Write reference.tum, points.ply, covariance.csv and refine.json below DIR")
      ->required();
  cmd->add_option("--covariance-every", args->covariance_stride,
                  "Covariance (covariance.csv) of every N-th registered frame; 0: none")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", args->quiet,
                "No progress lines (they go to stderr once a second when it is a terminal)");
  cmd->callback([args, &exit_code] { exit_code = run_refine_command(*args); });
}

}  // namespace geoposed::commands
