#pragma once
// A GNSS fix: one receiver epoch, assembled from the NMEA sentences of that epoch.
//
// Produced by drivers (the NMEA epoch assembler), consumed by fusion and the
// publishers; it lives in core so that neither has to include the other. Fields that
// the receiver did not send are empty, never invented.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/time.hpp"

namespace geoposed {

/// gpsd's TPV `mode`: 0 unknown, 1 no fix, 2 2D, 3 3D.
enum class GnssFixMode : int { kUnknown = 0, kNoFix = 1, k2D = 2, k3D = 3 };

/// GGA fix quality indicator (NMEA 0183).
enum class GnssQuality : int {
  kInvalid = 0,
  kGps = 1,        ///< autonomous (SPS)
  kDgps = 2,       ///< differential, incl. SBAS
  kPps = 3,        ///< PPS / precise
  kRtkFixed = 4,   ///< RTK, integer ambiguities fixed
  kRtkFloat = 5,   ///< RTK, float ambiguities
  kEstimated = 6,  ///< dead reckoning
  kManual = 7,
  kSimulation = 8,
};

/// Where a fix's position covariance came from.
enum class CovarianceSource : int {
  kNone = 0,  ///< no covariance known
  kGst = 1,   ///< GST pseudorange error statistics (sigmas and error ellipse)
  kDop = 2,   ///< DOPs times a configured user-equivalent range error (UERE)
};

/// How the fix's host time `t_ns` was obtained from its UTC epoch time.
enum class GnssTimeSource : int {
  kReceiveTime = 0,  ///< receive time of the sentences minus an estimated latency
  kPps = 1,          ///< PPS edge: sub-millisecond
};

/// One satellite of the receiver's sky view (NMEA GSV), for gpsd SKY reports.
struct GnssSatellite {
  char talker[3] = {0, 0, 0};  ///< NMEA talker of the GSV sentence ("GP", "GL", ...)
  int prn = 0;                 ///< satellite id as the receiver numbers it (NMEA)
  std::optional<int> elevation_deg;
  std::optional<int> azimuth_deg;
  std::optional<int> snr_dbhz;  ///< C/N0; empty when not tracked
  bool used = false;            ///< listed in a GSA of the same epoch
};

struct GnssFix {
  TimestampNs t_ns = 0;   ///< the epoch on the host clock (what fusion uses)
  TimestampNs rx_ns = 0;  ///< host receive time of the epoch's last sentence
  GnssTimeSource time_source = GnssTimeSource::kReceiveTime;
  /// UTC time of the epoch, nanoseconds since 1970-01-01 (no leap seconds), when the
  /// date is known (RMC or ZDA); else empty.
  std::optional<std::int64_t> utc_unix_ns;
  /// UTC time of day of the epoch [ns since midnight], always known for a fix.
  std::int64_t utc_time_of_day_ns = 0;

  GnssFixMode mode = GnssFixMode::kUnknown;
  GnssQuality quality = GnssQuality::kInvalid;

  /// Latitude, longitude and ellipsoidal height (HAE = MSL altitude + geoid separation).
  /// For a 2D fix the height is whatever the receiver reported (may be stale). When the
  /// receiver sent no geoid separation, the decoder takes it from a geoid model (EGM96)
  /// and says so in `geoid_separation_modelled`; without either the height is unknown:
  /// `height_known` is false and `position.height_m` is NaN.
  Geodetic position;
  bool height_known = false;
  std::optional<double> altitude_msl_m;
  std::optional<double> geoid_separation_m;
  bool geoid_separation_modelled = false;  ///< geoid_separation_m from the model, not sent
  /// The epoch sent no altitude: altitude_msl_m is the last 3D epoch's (<= 2.5 s old).
  bool altitude_held = false;

  /// Position covariance in the local ENU frame at the fix [m^2].
  std::optional<Eigen::Matrix3d> cov_enu;
  CovarianceSource cov_source = CovarianceSource::kNone;

  std::optional<double> speed_mps;               ///< speed over ground
  std::optional<double> track_deg;               ///< course over ground, true, clockwise from north
  std::optional<double> climb_mps;               ///< vertical speed (rarely sent)
  std::optional<double> magnetic_variation_deg;  ///< RMC: east positive

  std::optional<double> hdop, vdop, pdop;
  std::optional<int> satellites_used;
  std::optional<double> true_heading_deg;  ///< HDT (dual-antenna receivers)
  std::optional<double> dgps_age_s;        ///< GGA: age of differential corrections
  std::optional<int> dgps_station;         ///< GGA: differential reference station id

  /// Satellites in view (GSV) of this epoch; empty when the receiver sent no GSV.
  std::vector<GnssSatellite> satellites;

  bool has_position() const { return mode == GnssFixMode::k2D || mode == GnssFixMode::k3D; }
};

}  // namespace geoposed
