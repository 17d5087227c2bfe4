#include "geoposed/fusion/gnss_measurement.hpp"

#include <cmath>
#include <numbers>

namespace geoposed::fusion {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

}  // namespace

GnssConversion convert_gnss_fix(const GnssFix& fix, const EnuFrame& world, const GnssTuning& t) {
  GnssConversion out;
  if (!fix.has_position()) {
    out.reason = GnssRejectReason::kNoFix;
    return out;
  }
  const int qi = static_cast<int>(fix.quality);
  const double qscale = (qi >= 0 && qi < static_cast<int>(t.quality_variance_scale.size()))
                            ? t.quality_variance_scale[qi]
                            : 0.0;
  if (!(qscale > 0.0)) {
    out.reason = GnssRejectReason::kQuality;
    return out;
  }
  if (fix.hdop && *fix.hdop > t.max_hdop) {
    out.reason = GnssRejectReason::kHdop;
    return out;
  }
  if (fix.satellites_used && *fix.satellites_used < t.min_satellites) {
    out.reason = GnssRejectReason::kSatellites;
    return out;
  }
  const Geodetic& g = fix.position;
  if (!std::isfinite(g.latitude_deg) || !std::isfinite(g.longitude_deg) ||
      !std::isfinite(g.height_m) || std::fabs(g.latitude_deg) > 90.0) {
    out.reason = GnssRejectReason::kNonFinite;
    return out;
  }

  const Eigen::Matrix3d R_W_F = world.R_W_L(g);  // F: ENU at the fix
  Eigen::Matrix3d cov_F;                         // ENU at the fix
  if (fix.cov_enu && fix.cov_enu->allFinite()) {
    cov_F = *fix.cov_enu;
  } else {
    const double sh = fix.hdop ? *fix.hdop * t.uere_m : t.default_sigma_h_m;
    const double sv = fix.vdop   ? *fix.vdop * t.uere_m
                      : fix.hdop ? t.vdop_per_hdop * *fix.hdop * t.uere_m
                                 : t.default_sigma_v_m;
    // hdop * uere is the horizontal radial sigma: split over two axes.
    const double sh_axis = sh / std::sqrt(2.0);
    cov_F = Eigen::Vector3d(sh_axis * sh_axis, sh_axis * sh_axis, sv * sv).asDiagonal();
  }
  double scale = qscale * t.sigma_scale * t.sigma_scale;
  if (fix.hdop && *fix.hdop > t.hdop_inflate_from) {
    const double f = *fix.hdop / t.hdop_inflate_from;
    scale *= f * f;
  }
  cov_F *= scale;
  cov_F.diagonal() = cov_F.diagonal().cwiseMax(t.min_sigma_m * t.min_sigma_m);

  GnssMeasurement m;
  m.t_ns = fix.t_ns;
  m.quality = fix.quality;
  m.position.t_ns = fix.t_ns;
  m.position.p_WA = world.to_enu(g);
  m.position.cov_W = R_W_F * cov_F * R_W_F.transpose();
  m.position.horizontal_only = fix.mode == GnssFixMode::k2D;
  if (!m.position.p_WA.allFinite()) {
    out.reason = GnssRejectReason::kNonFinite;
    return out;
  }

  if (t.use_velocity && fix.speed_mps && fix.track_deg && std::isfinite(*fix.speed_mps) &&
      std::isfinite(*fix.track_deg) && *fix.speed_mps >= t.min_speed_for_velocity_mps) {
    const double tr = *fix.track_deg * kDegToRad;
    GnssVelocityMeasurement v;
    v.t_ns = fix.t_ns;
    Eigen::Vector3d v_F(*fix.speed_mps * std::sin(tr), *fix.speed_mps * std::cos(tr), 0.0);
    v.horizontal_only = true;
    if (fix.climb_mps && std::isfinite(*fix.climb_mps)) {
      v_F.z() = *fix.climb_mps;
      v.horizontal_only = false;
    }
    const double s2 = t.velocity_sigma_mps * t.velocity_sigma_mps * qscale;
    const Eigen::Matrix3d cv_F =
        Eigen::Vector3d(s2, s2, t.climb_sigma_mps * t.climb_sigma_mps * qscale).asDiagonal();
    v.v_WA = R_W_F * v_F;
    v.cov_W = R_W_F * cv_F * R_W_F.transpose();
    m.velocity = v;
  }
  if (fix.magnetic_variation_deg && std::isfinite(*fix.magnetic_variation_deg)) {
    m.magnetic_variation_rad = *fix.magnetic_variation_deg * kDegToRad;
  }
  out.measurement = m;
  return out;
}

}  // namespace geoposed::fusion
