#pragma once
// Alignment of an estimated trajectory to the truth before computing ATE.
//
// The alignment S = (s, R, t) maps estimated world coordinates onto true ones:
// p' = s R p + t, R'_WX = R R_WX. It is fitted on positions only (least squares over
// the associated pairs), so orientation errors never influence it.
//   none    S = identity: our output is geo-referenced, and this is the default.
//   posyaw  4-DoF: translation + rotation about the ENU z axis (up), closed form. The
//           right choice for visual-inertial estimates, whose roll and pitch are
//           observable from gravity.
//   se3     rotation + translation, Umeyama (Eigen::umeyama without scaling).
//   sim3    rotation + translation + scale, Umeyama (Eigen::umeyama with scaling).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace geoposed::bench {

enum class AlignmentMethod { kNone, kPosYaw, kSe3, kSim3 };

/// "none", "posyaw", "se3", "sim3".
std::optional<AlignmentMethod> parse_alignment_method(const std::string& name);
std::string to_string(AlignmentMethod method);

/// A similarity transform of the world: p' = scale * R * p + t.
struct Alignment {
  AlignmentMethod method = AlignmentMethod::kNone;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  /// True when the positions did not determine the transform (e.g. collinear positions
  /// for se3/sim3, no horizontal extent for posyaw): the fitted rotation is then one of
  /// many equally good ones.
  bool degenerate = false;
  /// The rotation was fitted to the orientations instead (rotation_from_orientations):
  /// the positions did not determine it.
  bool rotation_from_orientations = false;

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
  Eigen::Quaterniond apply(const Eigen::Quaterniond& q) const {
    return (Eigen::Quaterniond(R) * q).normalized();
  }
  /// Rotation about ENU z of R, in (-pi, pi]: the yaw of R's x axis projected on the
  /// horizontal plane (exact for posyaw, a summary for se3/sim3).
  double yaw_rad() const;
  /// The rotation angle of R [rad].
  double angle_rad() const;
};

/// For a degenerate alignment of an oriented trajectory (e.g. a camera that stood still:
/// coincident positions leave the rotation free), refits the rotation to the
/// orientations, R = argmin sum |R R_est_i - R_true_i|_F (the SO(3) projection of
/// sum R_true_i R_est_i^T; posyaw: its twist about z only), then the scale (sim3: least
/// squares given R, 1 when the positions have no spread) and the translation. Sets
/// rotation_from_orientations. Leaves a non-degenerate alignment (and `none`) unchanged.
void refit_rotation_from_orientations(Alignment& alignment,
                                      const std::vector<Eigen::Vector3d>& p_est,
                                      const std::vector<Eigen::Vector3d>& p_true,
                                      const std::vector<Eigen::Quaterniond>& q_est,
                                      const std::vector<Eigen::Quaterniond>& q_true);

/// Fits the alignment of `p_est` onto `p_true` (same length, pairwise associated).
/// Needs at least 1 pair for posyaw and 3 for se3/sim3; throws std::invalid_argument with
/// fewer (none needs nothing).
Alignment align(const std::vector<Eigen::Vector3d>& p_est,
                const std::vector<Eigen::Vector3d>& p_true, AlignmentMethod method);

}  // namespace geoposed::bench
