#pragma once
// CameraModel: a calibrated pinhole camera (session.yaml's cam0), pixels <-> bearings.
//
// The one place SLAM knows the lens: the front end and the geometry work on unit bearing
// vectors in the camera frame C (OpenCV: x right, y down, z forward), and bundle adjustment
// on undistorted normalised image-plane coordinates (x/z, y/z). Supports Kalibr's
// `pinhole-radtan` (k1 k2 p1 p2), `pinhole-equi` (equidistant k1..k4) and `none`
// (rectified images), at any resolution. Pixel centres are at integer coordinates (OpenCV).
//
// Invariant: the calibration it was made from was valid (finite positive focal lengths,
// a positive resolution, the coefficient count of its model); the constructor checks.
// project() is the inverse of bearing() inside the image (to < 1e-3 px); it refuses rays
// beyond the radius where the lens polynomial stops being one-to-one.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "geoposed/core/calibration.hpp"

namespace geoposed::slam {

class CameraModel {
 public:
  /// Throws std::invalid_argument naming the field when the calibration is not usable.
  explicit CameraModel(const CameraCalibration& calibration);

  int width() const;
  int height() const;
  /// Mean focal length [px]: converts pixel thresholds to angles (rad ~ px / focal).
  double focal_px() const;
  const CameraCalibration& calibration() const;

  /// The undistorted, unit-norm bearing vector in C of a (distorted) pixel. For an
  /// equidistant (fisheye) lens whose corners see beyond 90 degrees, z < 0 there.
  Eigen::Vector3d bearing(const Eigen::Vector2d& pixel) const;
  /// bearing() of many pixels at once (one OpenCV call; same results).
  std::vector<Eigen::Vector3d> bearings(const std::vector<Eigen::Vector2d>& pixels) const;

  /// The (distorted) pixel of a point p_C in front of the camera (z > 0); nullopt when
  /// it is behind the camera or outside the image (with `margin_px` inside the border).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_C, double margin_px = 0) const;

  /// True when the pixel lies inside the image, `margin_px` from the border: its
  /// coordinates in [margin, width - 1 - margin] x [margin, height - 1 - margin].
  bool in_image(const Eigen::Vector2d& pixel, double margin_px = 0) const;

 private:
  CameraCalibration calibration_;
  double max_radius_ = 0;  ///< normalised radius (x/z, y/z) up to which projection is 1:1
  double max_theta_ = 0;   ///< equidistant: angle from the axis up to which it is 1:1 [rad]
};

}  // namespace geoposed::slam
