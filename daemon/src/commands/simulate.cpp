// `geoposed simulate --out DIR [--scenario NAME] [--seed N] [--duration S]
// [--profile NAME|random]`, `geoposed simulate --list` and `--list-profiles`
// (../shared/spec/cli.md): writes a synthetic session with ground truth. Prints a JSON
// summary of what was written (with the drawn device under a profile).

#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/progress.hpp"
#include "commands.hpp"
#include "geoposed/core/error.hpp"
#include "geoposed/simulate/simulator.hpp"

namespace geoposed::commands {
namespace {

struct SimulateArgs {
  std::string out, scenario = "smoke", profile;
  std::uint64_t seed = 1;
  std::optional<double> duration;
  bool list = false, list_profiles = false, no_camera = false, quiet = false;
};

int run_simulate(const SimulateArgs& a) {
  using namespace geoposed::simulate;
  try {
    if (a.list) {
      for (const BuiltinScenario& b : builtin_scenarios()) {
        const Scenario s = parse_scenario(b.yaml, "<builtin>/" + b.name + ".yaml");
        std::cout << fmt::format("{:<15} {}\n", b.name, s.description);
      }
      return 0;
    }
    if (a.list_profiles) {
      for (const DeviceProfile& p : device_profiles())
        std::cout << fmt::format("{:<15} {}\n", p.name, p.description);
      return 0;
    }
    if (!a.profile.empty()) {
      try {
        find_device_profile(a.profile);
      } catch (const std::invalid_argument& e) {
        std::cerr << "geoposed simulate: --profile: " << e.what() << '\n';
        return 2;
      }
    }
    if (a.out.empty()) {
      std::cerr << "geoposed simulate: --out DIR is required (or --list)\n";
      return 2;
    }
    if (a.duration && !(*a.duration > 0 && *a.duration <= 86400)) {
      std::cerr << "geoposed simulate: --duration: expected seconds in (0, 86400]\n";
      return 2;
    }
    SimulateOptions options;
    options.seed = a.seed;
    options.duration_s = a.duration;
    options.camera = !a.no_camera;
    // A line a second on a terminal: the stream being written and how far it got.
    cli::Progress progress("geoposed simulate", cli::progress_wanted(a.quiet), std::cerr);
    double duration_s = 1;  // the simulator's, set below before anything is written
    if (progress.enabled())
      options.on_progress = [&progress, &duration_s](std::string_view stream, double t_s) {
        progress.tick([&] {
          return fmt::format("{}: {:.0f} of {:.0f} s ({:.0f} %), {} elapsed", stream, t_s,
                             duration_s, 100 * t_s / duration_s,
                             cli::format_duration(progress.elapsed_ns() * 1e-9));
        });
      };
    options.profile = a.profile;
    Simulator sim(find_scenario(a.scenario), options);
    duration_s = std::max(sim.duration_s(), 1e-9);
    const SimulationResult r = sim.write(a.out);
    nlohmann::ordered_json j;
    j["scenario"] = sim.scenario().name;
    j["out"] = a.out;
    j["seed"] = a.seed;
    j["duration_s"] = sim.duration_s();
    j["imu0"] = r.imu_samples;
    j["state_groundtruth_estimate0"] = r.ground_truth;
    j["cam0"] = r.camera_frames;
    j["mag0"] = r.mag_samples;
    j["gnss0_lines"] = r.nmea_lines;
    j["gnss0_corrupt_lines"] = r.nmea_corrupt;
    j["gnss0_epochs"] = r.gnss_epochs.size();
    j["gnss0_epochs_with_fix"] = r.gnss_epochs_with_fix;
    j["pps0"] = r.pps_edges;
    j["render_s"] = r.render_seconds;
    j["wall_s"] = r.total_seconds;
    if (sim.device()) j["device"] = nlohmann::ordered_json::parse(device_json(*sim.device()));
    std::cout << j.dump(2) << '\n';
    return 0;
  } catch (const InputError& e) {
    std::cerr << "geoposed simulate: " << e.what() << '\n';
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "geoposed simulate: " << a.scenario << ": " << e.what() << '\n';
    return 1;
  }
}

}  // namespace

void register_simulate(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Write a synthetic session with ground truth (same seed, same bytes)");
  cmd->add_option("--out", a->out, "Session directory to write");
  cmd->add_option("--scenario", a->scenario,
                  "Built-in scenario name (see --list) or a scenario .yaml file")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Random seed of the sensor noise")->capture_default_str();
  cmd->add_option("--duration", a->duration, "Override the scenario's duration [s]");
  cmd->add_flag("--no-camera", a->no_camera,
                "Leave out the camera stream (fast IMU+GNSS sessions)");
  cmd->add_option("--profile", a->profile,
                  "Draw the sensors' defects from a device profile with the seed: raw-iio, "
                  "phone, car or random (see --list-profiles; docs/simulator.md)");
  cmd->add_flag("--list", a->list, "List the built-in scenarios");
  cmd->add_flag("-q,--quiet", a->quiet,
                "No progress lines (they go to stderr once a second when it is a terminal)");
  cmd->add_flag("--list-profiles", a->list_profiles, "List the device profiles");
  cmd->callback([a, &exit_code] { exit_code = run_simulate(*a); });
}

}  // namespace geoposed::commands
