#pragma once
// gpsd client-protocol reports (JSON: TPV, ATT, SKY, ...; NMEA 0183: GGA, RMC, GSA,
// GST) generated from the fused state, for the gpsd-compatible endpoint.
//
// Field rules (gpsd 3.22 protocol, proto_major 3): fields without a value are left
// out; standard fields come first in gpsd's order; nothing of our own goes into a gpsd
// class (libgps stops parsing some classes at the first unknown key): geoposed's own
// data goes into the class "GEOPOSE".
//
// TPV comes from the one gpsd TPV formatter (drivers/nmea/tpv_json.hpp), the one
// `geoposed gnss decode` prints with: the same fields, formats and meanings (error
// estimates 1.96 x RMS from the fused position covariance rotated into the local ENU
// frame; geoidSep from the receiver, else EGM96). NMEA GST carries 1-sigma values.
//
// ATT reports the attitude of the device frame D (docs/service.md): with a camera
// calibration, D is fixed to the camera: x_D along the optical axis (z_C), y_D to the
// image's left (-x_C), z_D to the image's top (-y_C); so a hand-held device filming the
// horizon upright reads pitch 0, roll 0, heading = the bearing it films. Without a
// camera calibration D is the body (IMU) frame, taken as x forward, y left, z up.
// heading: of x_D clockwise from true north; pitch: x_D above the horizon, positive up;
// roll: about x_D, positive when the right side (-y_D) goes down.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"
#include "geoposed/drivers/nmea/tpv_json.hpp"

namespace geoposed::service {

inline constexpr const char* kGpsdDevice = "geoposed";

/// What the reports are generated from: the latest fused pose (body frame), the world
/// origin, UTC when known, the receiver's latest fix (mode, DOPs, geoid height) and,
/// when a camera is calibrated, the camera's orientation in the body frame.
struct FusedState {
  PoseEstimate pose;
  Geodetic origin;
  std::optional<std::int64_t> utc_unix_ns;
  std::optional<GnssFix> fix;
  std::optional<Eigen::Quaterniond> q_BC;  ///< camera in body (T_cam_imu's rotation, inverted)
};

/// ISO 8601 UTC with milliseconds, "2026-12-13T17:54:36.123Z" (drivers::nmea::iso8601_utc).
std::string iso8601(std::int64_t utc_unix_ns);

/// The rotation from the device frame D (above) to the body frame: R_B_C R_C_D with a
/// camera, identity without.
Eigen::Matrix3d device_in_body(const FusedState& s);

/// The TPV report of the fused state (tpv_json formats it).
drivers::nmea::TpvReport tpv_report(const FusedState& s);

std::string version_json(const std::string& software_version);
std::string devices_json();
std::string tpv_json(const FusedState& s);
std::string att_json(const FusedState& s);
std::string sky_json(const GnssFix& fix);
/// {"class":"GEOPOSE", ..., GeoPose Basic-Quaternion fields}: geoposed's own class.
std::string geopose_json(const FusedState& s);

/// GGA, RMC, GSA, GST (talker GP), each "$...*HH\r\n".
std::vector<std::string> nmea_sentences(const FusedState& s);

}  // namespace geoposed::service
