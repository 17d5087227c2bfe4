#pragma once
// Test data for the SLAM front end: a session's camera frames decoded, its cam0
// calibration, and the true camera pose T_W_C at any frame time (from the ground truth
// and T_cam_imu). Reads the real EuRoC clip of the shared data folder or a session the
// simulator writes.

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <vector>

#include "geoposed/core/calibration.hpp"
#include "geoposed/core/pose.hpp"
#include "geoposed/core/samples.hpp"

namespace geoposed::testing {

struct SessionFrames {
  CameraCalibration cam0;
  std::vector<TimestampNs> t_ns;  ///< camera timestamps (camera clock)
  std::vector<cv::Mat> images;    ///< as stored
  std::vector<GroundTruthState> truth;

  /// T_W_C at camera time t (the body truth interpolated at t + timeshift_cam_imu).
  Pose T_W_C(TimestampNs t_cam_ns) const;
};

/// Every camera frame of the session at `dir` (at most `max_frames`).
SessionFrames read_session_frames(const std::filesystem::path& dir,
                                  std::size_t max_frames = 100000);

/// The shared data folder's EuRoC clip (GEOPOSED_SHARED_DATA_DIR/euroc-v1_01-micro), or
/// nullopt when it is not there.
std::optional<std::filesystem::path> euroc_micro_dir();

/// A `smoke` session of `duration_s` seconds rendered by the simulator into `dir`.
void simulate_smoke(const std::filesystem::path& dir, double duration_s, std::uint64_t seed = 1);

}  // namespace geoposed::testing
