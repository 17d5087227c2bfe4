#pragma once
// gpsd client-protocol reports (JSON: TPV, ATT, SKY, ...; NMEA 0183: GGA, RMC, GSA,
// GST) generated from the fused state, for the gpsd-compatible endpoint.
//
// Field rules (gpsd 3.22 protocol, proto_major 3): fields without a value are left
// out; standard fields come first in gpsd's order; nothing of our own goes into a gpsd
// class (libgps stops parsing some classes at the first unknown key): geoposed's own
// data goes into the class "GEOPOSE".
//
// Error estimates: epx/epy/epv are 95% (1.96 sigma per axis) from the fused position
// covariance rotated into the local ENU frame; NMEA GST carries 1-sigma values.
// ATT assumes the body frame is x forward, y left, z up (heading of x clockwise from
// true north, pitch nose up, roll right side down positive).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/core/pose_estimate.hpp"

namespace geoposed::service {

inline constexpr const char* kGpsdDevice = "geoposed";

/// What the reports are generated from: the latest fused pose (body frame), the world
/// origin, UTC when known, and the receiver's latest fix (mode, DOPs, geoid height).
struct FusedState {
  PoseEstimate pose;
  Geodetic origin;
  std::optional<std::int64_t> utc_unix_ns;
  std::optional<GnssFix> fix;
};

/// ISO 8601 UTC with milliseconds, "2026-12-13T17:54:36.123Z".
std::string iso8601(std::int64_t utc_unix_ns);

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
