#pragma once
// Accuracy metrics of an associated (and aligned) trajectory: ATE, rotation errors, RPE
// over travelled-distance windows, and NEES of the filter's reported covariance.
// Exact definitions: docs/bench.md.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <vector>

#include "geoposed/bench/alignment.hpp"
#include "geoposed/bench/association.hpp"
#include "geoposed/bench/nees_band.hpp"

namespace geoposed::bench {

/// Summary of non-negative error magnitudes. All values are NaN when count == 0.
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0, mean = 0, median = 0, max = 0;
};
ErrorStats error_stats(std::vector<double> values);

/// The orientation error between a true and an estimated orientation of the same frame,
/// from the world-frame error rotation R_d = R_true * R_est^T (R_true = R_d * R_est):
///   angle: the rotation angle of R_d (= |dtheta| with q_true = q_est * Exp(dtheta));
///   tilt:  the angle between ENU up and R_d * up, i.e. between the true and estimated
///          gravity directions in the frame: the combined roll/pitch error;
///   yaw:   the twist of R_d about ENU up, 2*atan2(q_z, q_w) of R_d in (-pi, pi]: the
///          heading error. cos(angle/2) = cos(tilt/2) * cos(yaw/2) holds exactly.
struct RotationError {
  double angle_rad = 0, tilt_rad = 0, yaw_rad = 0;
};
RotationError rotation_error(const Eigen::Quaterniond& q_W_true, const Eigen::Quaterniond& q_W_est);

/// Roll, pitch, yaw of a body orientation (Z-Y-X intrinsic: R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Vector3d euler_zyx(const Eigen::Quaterniond& q_WB);

/// Absolute trajectory error of an associated trajectory after an alignment.
/// Position error e = p_true - (s R p_est + t), in W.
struct AteResult {
  ErrorStats position;    ///< |e|
  ErrorStats horizontal;  ///< |(e_x, e_y)| (east, north)
  ErrorStats vertical;    ///< |e_z| (up)
  bool oriented = false;  ///< the trajectory has orientations (not gnss.tum)
  ErrorStats rotation;    ///< angle of R_d [deg]
  ErrorStats tilt;        ///< combined roll/pitch error [deg]
  ErrorStats yaw;         ///< |heading error| [deg]
  ErrorStats roll;        ///< |roll_true - roll_est| of the body frame, Z-Y-X Euler [deg]
  ErrorStats pitch;       ///< |pitch_true - pitch_est| of the body frame [deg]
};

/// `T_X_B` converts X-frame poses to body poses for the Euler roll/pitch (identity when
/// X is the body; T_C_B for the camera).
AteResult compute_ate(const std::vector<AssociatedPair>& pairs, const Alignment& alignment,
                      bool oriented, const Pose& T_X_B = Pose{});

/// Relative pose error over windows of travelled (true) distance d. For every start pair
/// i, the end pair j is the first with dist(j) - dist(i) >= d, dist being the cumulative
/// length of the true positions of the associated pairs. Oriented trajectories:
/// E = (T_true_i^-1 T_true_j)^-1 (T_est_i^-1 T_est_j); translation error |trans(E)|,
/// rotation error angle(E). Position-only trajectories: |(p_est_j - p_est_i) -
/// (p_true_j - p_true_i)|. Estimates are taken after the alignment (sim3 scale matters).
struct RpeWindow {
  double distance_m = 0;
  ErrorStats translation_m;
  ErrorStats translation_pct;        ///< 100 * translation_m / d
  ErrorStats rotation_deg;           ///< empty for position-only trajectories
  ErrorStats rotation_deg_per_100m;  ///< 100 * rotation_deg / d
};
std::vector<RpeWindow> compute_rpe(const std::vector<AssociatedPair>& pairs,
                                   const Alignment& alignment, bool oriented,
                                   const std::vector<double>& distances_m);

/// Normalised estimation error squared e^T P^-1 e, or nullopt when P is not positive
/// definite (Cholesky fails) or not finite.
std::optional<double> nees(const Eigen::VectorXd& e, const Eigen::MatrixXd& P);

/// The error state of a pose estimate against the truth in the conventions of
/// docs/conventions.md: [dp = p_true - p_est, dtheta = Log(q_est^-1 q_true)].
Eigen::Matrix<double, 6, 1> pose_error(const Pose& T_true, const Pose& T_est);

/// Statistics of one NEES series of a d-dof error.
struct NeesStats {
  std::size_t dof = 0;
  std::size_t count = 0;
  double mean = 0, median = 0;  ///< NaN when count == 0
  /// Fraction of rows inside the two-sided 95% band of one chi2(d) sample.
  double fraction_in_band = 0;
  /// Fraction of rows with NEES < chi2inv(0.95, d): the error lies inside the 95%
  /// ellipsoid of the reported covariance ("coverage").
  double coverage95 = 0;
};
NeesStats nees_stats(const std::vector<double>& values, std::size_t dof);

}  // namespace geoposed::bench
