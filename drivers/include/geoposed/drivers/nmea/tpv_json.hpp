#pragma once
// gpsd's TPV report: the one formatter behind `geoposed gnss decode` (a GnssFix) and the
// gpsd-compatible endpoint (the fused pose, daemon/service/gpsd_reports), so that both
// print the same TPV for the same fix. Field names, order, number formats and meanings
// are gpsd 3.22's (gpsd_json(5), checked against what gpsd 3.22 prints: docs/gnss.md):
//
// * `status` only where gpsd writes it: 2 DGPS, 3 RTK fixed, 4 RTK float, 5 dead
//   reckoning (GGA quality 6, mode E), 7 manual/surveyed time, 8 simulated, 9 P(Y) /
//   precise; absent for a plain GPS fix (gpsd's 1) and for no fix.
// * `time` ISO 8601 UTC with milliseconds (truncated), only when the date is known.
// * `altHAE`, `altMSL`, `alt` (gpsd 3.22 still writes the deprecated `alt` = altMSL),
//   `geoidSep` only for 3D fixes.
// * Error estimates at gpsd's "95 % confidence": every one is k = 1.96 times an RMS error
//   (gpsd's own are DOP x a 95 % UERE, i.e. one factor on the RMS error):
//   epx = k sigma_E, epy = k sigma_N, epv = k sigma_U, eph = k sqrt(sigma_E^2 + sigma_N^2),
//   sep = k sqrt(sigma_E^2 + sigma_N^2 + sigma_U^2), from the ENU position covariance.
// Unknown fields are left out, never invented.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "geoposed/core/gnss_fix.hpp"

namespace geoposed::drivers::nmea {

/// The scale from an RMS error to gpsd's "95 %" error estimates (two-sided 95 % quantile
/// of a normal distribution).
inline constexpr double kTpvErrorScale = 1.96;

/// One TPV report before formatting: what each field holds, in gpsd's units.
struct TpvReport {
  std::string device;  ///< gpsd's `device`; empty: left out
  int mode = 1;        ///< 0 unknown, 1 no fix, 2 2D, 3 3D
  int status = 0;      ///< gpsd's status; 0: left out (see tpv_status)
  std::optional<std::int64_t> utc_unix_ns;
  std::optional<double> lat_deg, lon_deg;
  std::optional<double> alt_hae_m, alt_msl_m, geoid_sep_m;  ///< written for mode 3 only
  std::optional<double> epx_m, epy_m, epv_m, eph_m, sep_m;
  std::optional<double> track_deg, speed_mps, climb_mps;
  std::optional<std::int64_t> rx_time_ns;  ///< `gnss decode` only (not a gpsd field)
};

/// gpsd's TPV status for a quality, or 0 when gpsd leaves `status` out.
int tpv_status(GnssQuality quality);

/// Fills epx, epy, eph, sep (and epv when `vertical`) from an ENU covariance [m^2].
void set_tpv_errors(const Eigen::Matrix3d& cov_enu, bool vertical, TpvReport& report);

/// The report of a decoded fix (no device, no rx_time_ns).
TpvReport tpv_report(const GnssFix& fix);

/// Appends the TPV object (no trailing newline) to `out`.
void append_tpv_json(const TpvReport& report, std::string& out);
std::string tpv_json(const TpvReport& report);

/// tpv_report(fix) with rx_time_ns, appended (what `gnss decode` prints).
void append_tpv_json(const GnssFix& fix, std::optional<std::int64_t> rx_time_ns, std::string& out);

/// "2024-06-13T12:35:20.000Z" for Unix nanoseconds (milliseconds, truncated towards the
/// past): the one ISO 8601 formatter of gpsd reports.
std::string iso8601_utc(std::int64_t unix_ns);
void append_iso8601_utc(std::int64_t unix_ns, std::string& out);

}  // namespace geoposed::drivers::nmea
