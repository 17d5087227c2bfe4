#pragma once
// The body's estimate from one GNSS fix alone, for the time before the filter is
// initialised (issue 11, "no silent gaps": from the first fix the service publishes
// position and velocity with their covariance; the orientation only once initialised).
//
// Position: the antenna's, with the fix's reported covariance plus |p_BA|^2 per axis
// (the orientation, and so where the body is relative to the antenna, is unknown); a 2D
// fix's height gets at least 10 m sigma. Velocity: the fix's, with its covariance; without
// a climb rate the vertical is 0 with 0.5 m/s sigma (as the initialiser assumes).
// Orientation: not valid (PoseEstimate::orientation_valid false, identity, zero block).

#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/fusion/gnss_measurement.hpp"

namespace geoposed::fusion {

PoseEstimate gnss_only_estimate(const GnssMeasurement& m, const Eigen::Vector3d& p_BA);

}  // namespace geoposed::fusion
