#pragma once
// Evaluation of one replay output directory against its session's ground truth: every
// trajectory file present (filter, camera, keyframes, gnss), the filter's NEES and the
// replay's runtime. Files that are absent are listed, not fatal.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/bench/alignment.hpp"
#include "geoposed/bench/association.hpp"
#include "geoposed/bench/metrics.hpp"

namespace geoposed::bench {

struct EvaluateOptions {
  AlignmentMethod alignment = AlignmentMethod::kNone;
  std::vector<double> rpe_distances_m = {10.0, 50.0, 100.0};
  DurationNs max_gap_ns = 50'000'000;  ///< truth samples further apart are not interpolated
  /// camera.tum / keyframes.tum are stamped with raw camera times: add the session's
  /// timeshift_cam_imu before looking up the truth.
  bool camera_timeshift = false;
};

/// The per-pair errors of one trajectory, after the alignment, in time order (for plots).
struct ErrorSeries {
  std::vector<TimestampNs> t_ns;
  std::vector<Eigen::Vector3d> p_est;    ///< aligned estimate in W
  std::vector<Eigen::Vector3d> e_p;      ///< p_true - p'_est in W (east, north, up)
  std::vector<Eigen::Vector3d> dtheta;   ///< Log(q'_est^-1 q_true), body frame (oriented only)
  std::vector<double> rotation_deg;      ///< angle of the error rotation (oriented only)
};

/// The evaluation of one trajectory file.
struct TrajectoryReport {
  std::string name;  ///< "filter", "camera", "keyframes", "gnss"
  std::filesystem::path file;
  std::string frame;     ///< "B" (body), "C" (camera), "A" (GNSS antenna)
  bool oriented = true;  ///< false for gnss.tum (its identity orientation is no estimate)
  std::size_t rows = 0;
  std::size_t associated = 0, outside_span = 0, gap = 0;
  /// Set when the trajectory could not be evaluated (e.g. too few poses for the
  /// alignment, no cam0 calibration); the metrics below are then empty.
  std::string error;
  Alignment alignment;
  AteResult ate;
  std::vector<RpeWindow> rpe;
  ErrorSeries series;
};

/// NEES of filter.tum against the truth with filter_cov.csv (and filter_state.csv).
/// Computed on the unaligned estimate: the covariance describes the geo-referenced
/// estimate itself.
struct NeesReport {
  std::size_t cov_rows = 0;
  std::size_t evaluated = 0;           ///< filter rows with truth and a covariance row
  std::size_t without_covariance = 0;  ///< associated filter rows with no covariance row
  std::size_t not_positive_definite = 0;
  bool full_available = false;  ///< 15-dof NEES computed
  std::string full_unavailable_reason;
  NeesStats position, orientation, pose, full;  ///< 3, 3, 6, 15 dof
  /// The series, for Monte-Carlo aggregation over runs.
  std::vector<TimestampNs> t_ns, full_t_ns;
  std::vector<double> position_values, orientation_values, pose_values, full_values;
};

struct RuntimeReport {
  std::optional<double> wall_time_s, session_duration_s, real_time_factor;
  nlohmann::json summary;  ///< summary.json as written by the replay
};

struct RunReport {
  std::filesystem::path session, result_dir;
  EvaluateOptions options;
  std::size_t truth_rows = 0, truth_skipped = 0;
  bool truth_has_velocity = false, truth_has_biases = false;
  std::vector<TrajectoryReport> trajectories;  ///< present trajectory files, fixed order
  std::vector<std::string> absent;             ///< result files that were not there
  std::optional<NeesReport> nees;
  std::optional<RuntimeReport> runtime;
  std::vector<std::string> notes;

  const TrajectoryReport* trajectory(const std::string& name) const;
};

/// Evaluates RESULT_DIR against SESSION. Throws InputError when the session cannot be
/// opened or has no ground truth, or when a present file is malformed (naming file and
/// line); absent files are listed in `absent`.
RunReport evaluate_run(const std::filesystem::path& session_dir,
                       const std::filesystem::path& result_dir, const EvaluateOptions& options);

}  // namespace geoposed::bench
