#pragma once
// Turns a core GnssFix into filter measurements in W: position (antenna) and velocity,
// each with a covariance in W, inflated by the fix quality, or rejected with a reason.
//
// The fix covariance is in the ENU frame at the fix; it is rotated into W (ENU at the
// session origin) exactly, as is the velocity from speed/track (track is true north at
// the fix; the rotation is EnuFrame::R_W_L). Without a covariance: sigma = hdop * uere
// (horizontal), vdop * uere (vertical), else the configured defaults.

#include <array>
#include <optional>

#include "geoposed/core/geodesy.hpp"
#include "geoposed/core/gnss_fix.hpp"
#include "geoposed/fusion/gnss_position_update.hpp"
#include "geoposed/fusion/gnss_velocity_update.hpp"

namespace geoposed::fusion {

struct GnssTuning {
  /// Covariance multiplier (sigma^2) by GnssQuality (index = enum value, 0..8); 0 rejects.
  std::array<double, 9> quality_variance_scale = {0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0};
  /// Multiplies the receiver's reported position sigma (GST, or DOP-based). Consumer
  /// receivers understate their error, most where multipath dominates: the simulator's
  /// consumer receiver by 1.3x in the open and 1.5x in a street canyon (per-axis RMS of
  /// error / reported sigma; docs/fusion.md). 1.3 with the 40 s correlation below keeps
  /// 95% coverage in the canyon and the 15-dof ANEES in its band (docs/BENCHMARKS.md).
  /// Set 1 for a receiver whose reported accuracy has been checked against a survey.
  double sigma_scale = 1.3;
  double uere_m = 4.0;             ///< user-equivalent range error for DOP-based sigma
  double default_sigma_h_m = 5.0;  ///< without covariance and DOPs
  double default_sigma_v_m = 10.0;
  /// VDOP / HDOP assumed for a fix with HDOP but neither a covariance nor VDOP (the
  /// drivers' UereTable::vertical_to_horizontal): vertical sigma = this * hdop * uere
  /// against hdop * uere / sqrt(2) per horizontal axis, 2.3x. The GPS SPS Performance
  /// Standard's global 95 % figures give a vertical/horizontal ratio of 1.7 (15 m / 9 m).
  double vdop_per_hdop = 1.6;
  double min_sigma_m = 0.01;  ///< floor per axis
  double max_hdop = 10.0;     ///< above: rejected
  int min_satellites = 4;     ///< below (when known): rejected
  /// hdop above this inflates the covariance by (hdop / hdop_inflate_from)^2.
  double hdop_inflate_from = 3.0;
  double velocity_sigma_mps = 0.3;  ///< per horizontal axis, before quality scaling
  double climb_sigma_mps = 0.3;
  bool use_velocity = true;
  double min_speed_for_velocity_mps = 0.0;
  /// Correlation time of the receiver's position error [s] (multipath, atmosphere): a
  /// fix dt after the previous one has its covariance scaled by max(1, this / dt).
  /// 0 treats fixes as independent. With vertical_bias_fraction > 0 only the horizontal.
  double error_correlation_s = 40.0;
  /// Share of the reported vertical sigma that is the receiver's slowly varying error
  /// (atmosphere, multipath), estimated as the Gauss-Markov state c_U instead of
  /// de-weighting: sigma_c = this * sigma_v; the rest, sqrt(1 - this^2) sigma_v, is
  /// de-weighted like the horizontal (error_correlation_s).
  /// 0: no state, the vertical de-weighted like the horizontal (docs/fusion.md,
  /// "Vertical channel").
  double vertical_bias_fraction = 0.8;
  /// Correlation time of c_U [s] (issue 11: 20-300 s for consumer receivers).
  double vertical_bias_tau_s = 60.0;
};

enum class GnssRejectReason { kNone, kNoFix, kQuality, kHdop, kSatellites, kNonFinite };

struct GnssMeasurement {
  TimestampNs t_ns = 0;
  GnssPositionMeasurement position;
  std::optional<GnssVelocityMeasurement> velocity;
  std::optional<double> magnetic_variation_rad;
  GnssQuality quality = GnssQuality::kInvalid;
};

struct GnssConversion {
  std::optional<GnssMeasurement> measurement;
  GnssRejectReason reason = GnssRejectReason::kNone;
};

GnssConversion convert_gnss_fix(const GnssFix& fix, const EnuFrame& world, const GnssTuning& t);

}  // namespace geoposed::fusion
