#pragma once
// The simulator: builds the scene and trajectory of a scenario, drives every sensor model
// on one timeline and writes a session (../shared/spec/session-format.md) with
// SessionWriter. Deterministic: the same scenario, seed and options give the same bytes.
//
// Timeline. Scenario time t [s] starts at 0. The host clock reads
//   host_ns(t) = host_start_ns + round(t * 1e9),
// host_start_ns = 1e12 + a seed-dependent offset below 1 s. UTC at t = 0 is
// utc_start + a seed-dependent fraction of a second, so GNSS epochs (whole multiples of
// the GNSS period in UTC) and PPS edges (whole UTC seconds) fall between IMU samples.
// IMU samples (and ground truth) at host_start_ns + k * period; camera frames at
// t = start_s + k / rate, written with t_cam = t_imu - timeshift_cam_imu.

#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string_view>
#include <vector>

#include "geoposed/core/pose.hpp"
#include "geoposed/core/session.hpp"
#include "geoposed/simulate/device_profile.hpp"
#include "geoposed/simulate/gnss_model.hpp"
#include "geoposed/simulate/renderer.hpp"
#include "geoposed/simulate/scenario.hpp"
#include "geoposed/simulate/scene.hpp"
#include "geoposed/simulate/trajectory.hpp"

namespace geoposed::simulate {

struct SimulateOptions {
  std::uint64_t seed = 1;
  std::optional<double> duration_s;  ///< overrides the scenario's
  bool camera = true;                ///< false: no cam0 stream even if the scenario has one
  /// Progress (for a command's progress lines): called while writing, with the stream
  /// being written (imu0, mag0, gnss0, pps0, cam0, one after another) and the session
  /// time [s] it has reached. On the writing thread; must be cheap.
  std::function<void(std::string_view stream, double t_s)> on_progress;
  /// A device profile (device_profile.hpp) to draw the sensors' defects from with `seed`;
  /// empty: the scenario's sensors as written. The drawn device goes to
  /// state_groundtruth_estimate0/device.json.
  std::string profile;
};

/// What a run wrote, plus the GNSS truth for tests.
struct SimulationResult {
  std::size_t imu_samples = 0, ground_truth = 0, camera_frames = 0, mag_samples = 0, nmea_lines = 0,
              nmea_corrupt = 0, pps_edges = 0, gnss_epochs_with_fix = 0;
  std::vector<GnssEpochTruth> gnss_epochs;
  std::vector<NmeaLine> nmea;  ///< every line as written, with its corrupt flag
  double render_seconds = 0.0, total_seconds = 0.0;
};

class Simulator {
 public:
  Simulator(Scenario scenario, SimulateOptions options);
  ~Simulator();

  /// Writes the whole session below `dir` (created; existing files are overwritten).
  SimulationResult write(const std::filesystem::path& dir);

  /// The scenario as simulated (with the drawn device applied).
  const Scenario& scenario() const { return scenario_; }
  /// The drawn device, when a profile was given.
  const std::optional<DeviceDraw>& device() const { return device_; }
  const Scene& scene() const { return *scene_; }
  const Trajectory& trajectory() const { return trajectory_; }
  double duration_s() const { return duration_s_; }
  TimestampNs host_start_ns() const { return host_start_ns_; }
  TimestampNs host_ns(double t_s) const;
  /// Session metadata (origin and calibration, with T_cam_imu) as written.
  SessionMetadata metadata() const;
  /// T_cam_imu = T_C_B of the rig.
  Pose T_C_B() const { return T_C_B_; }
  /// The true camera pose T_W_C at scenario time t (on the IMU clock).
  Pose T_W_C(double t_s) const;
  /// The camera renderer (constructed on first use).
  const Renderer& renderer();
  /// Renders the noise-free radiance at scenario time t with motion blur as configured.
  cv::Mat render_radiance(double t_s);

 private:
  Scenario scenario_;
  SimulateOptions options_;
  double duration_s_;
  std::optional<DeviceDraw> device_;
  std::unique_ptr<Scene> scene_;
  Trajectory trajectory_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<EnuFrame> enu_;
  Pose T_C_B_;
  TimestampNs host_start_ns_ = 0;
  std::int64_t utc_at_zero_ns_ = 0;
};

}  // namespace geoposed::simulate
