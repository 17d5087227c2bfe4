#pragma once
// OGC GeoPose 1.0 Basic-Quaternion (JSON: {"position":{"lat","lon","h"},
// "quaternion":{"x","y","z","w"}}).
//
// GeoPose Basic's outer frame is the local East-North-Up tangent frame AT THE POSE'S
// OWN POSITION (WGS84, ellipsoidal height h), and the quaternion rotates that frame
// into the object's frame, i.e. it is q_L_X with v_L = R(q) v_X. geoposed's q_W_X is
// relative to ENU at the session origin, so the conversion is
//   q_L_X = q_L_W * q_W_X,  R_L_W = EnuFrame(origin).R_W_L(position)^T,
// which matters once the pose is more than a few hundred metres from the origin
// (the tangent frames differ by the angle between the two verticals).

#include <Eigen/Geometry>

#include "geoposed/core/geodesy.hpp"

namespace geoposed::proto {

struct GeoPoseBasicQuaternion {
  Geodetic position;                                          ///< lat, lon [deg], h [m]
  Eigen::Quaterniond q_L_X = Eigen::Quaterniond::Identity();  ///< local ENU -> object
};

/// The GeoPose of an object at `position` whose orientation is q_W_X in the ENU frame
/// W at `origin`.
GeoPoseBasicQuaternion to_geopose(const Geodetic& origin, const Geodetic& position,
                                  const Eigen::Quaterniond& q_W_X);

}  // namespace geoposed::proto
