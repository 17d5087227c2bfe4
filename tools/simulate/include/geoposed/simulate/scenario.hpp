#pragma once
// A scenario: everything that defines a simulated session, read from a YAML file
// (tools/simulate/scenarios/*.yaml are built in; users write their own). The reference
// of the keys is docs/simulator.md. Unknown keys and bad values are errors naming the
// file, line and key.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/geodesy.hpp"
#include "geoposed/simulate/gnss_model.hpp"
#include "geoposed/simulate/imu_model.hpp"
#include "geoposed/simulate/mag_model.hpp"
#include "geoposed/simulate/renderer.hpp"
#include "geoposed/simulate/scene.hpp"
#include "geoposed/simulate/trajectory.hpp"

namespace geoposed::simulate {

/// Scenario key `cam0`. The camera looks along x_P of the platform, turned by yaw/pitch.
struct CameraConfig {
  bool enabled = true;
  CameraCalibration calibration;  ///< intrinsics, distortion, resolution, rate; T_cam_imu derived
  double yaw_deg = 0.0;           ///< camera turned left of x_P
  double pitch_deg = 0.0;         ///< camera turned up
  double roll_deg = 0.0;  ///< camera rolled about its optical axis (clockwise seen from behind)
  Eigen::Vector3d p_BC = Eigen::Vector3d(0.02, 0.05, 0.0);  ///< camera centre in B [m]
  double start_s = 0.013;  ///< time of the first frame after the session start
  ImagerConfig imager;
  CameraConfig();
};

/// Scenario key `pps0`.
struct PpsConfig {
  bool enabled = true;
  double offset_us = 15.0;  ///< constant latency of the edge timestamp
  double jitter_us = 2.0;   ///< one-sigma jitter
};

struct Scenario {
  std::string name, description;
  std::filesystem::path source;  ///< file it came from ("<builtin>/NAME.yaml" if embedded)
  double duration_s = 60.0;
  Geodetic origin{47.070714, 15.438129, 353.0};  ///< Graz, Hauptplatz (ellipsoidal height)
  std::string utc_start = "2026-06-21T10:00:00";
  std::int64_t utc_start_ns = 0;  ///< parsed utc_start
  SceneConfig scene;
  TrajectoryConfig trajectory;
  CameraConfig cam0;
  ImuConfig imu0;
  GnssConfig gnss0;
  MagConfig mag0;
  PpsConfig pps0;
};

/// Parses scenario YAML `text`; `source` names it in errors. Throws InputError.
Scenario parse_scenario(const std::string& text, const std::filesystem::path& source);
/// Reads a scenario file. Throws InputError.
Scenario load_scenario_file(const std::filesystem::path& file);

/// A scenario compiled into the binary.
struct BuiltinScenario {
  std::string name;
  std::string yaml;
};
const std::vector<BuiltinScenario>& builtin_scenarios();

/// A built-in scenario by name, or else a YAML file by path (anything ending in .yaml /
/// .yml or containing a '/'). Throws InputError naming what was looked for.
Scenario find_scenario(const std::string& name_or_path);

}  // namespace geoposed::simulate
