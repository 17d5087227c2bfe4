#include "geoposed/drivers/gnss_covariance.hpp"

#include <cmath>
#include <numbers>

namespace geoposed::drivers {

std::optional<double> UereTable::for_quality(GnssQuality quality) const {
  switch (quality) {
    case GnssQuality::kGps:
      return autonomous_m;
    case GnssQuality::kDgps:
      return dgps_m;
    case GnssQuality::kPps:
      return precise_m;
    case GnssQuality::kRtkFixed:
      return rtk_fixed_m;
    case GnssQuality::kRtkFloat:
      return rtk_float_m;
    case GnssQuality::kEstimated:
      return dead_reckoning_m;
    default:
      return std::nullopt;
  }
}

std::optional<Eigen::Matrix3d> covariance_from_gst(const nmea::Gst& gst) {
  if (!gst.sigma_alt_m) return std::nullopt;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  const bool ellipse = gst.sigma_major_m && gst.sigma_minor_m && gst.orientation_deg &&
                       (*gst.sigma_major_m > 0.0 || *gst.sigma_minor_m > 0.0);
  if (ellipse) {
    const double th = *gst.orientation_deg * std::numbers::pi / 180.0;
    const Eigen::Vector2d u(std::sin(th), std::cos(th));
    const Eigen::Vector2d v(std::cos(th), -std::sin(th));
    const double a = *gst.sigma_major_m, b = *gst.sigma_minor_m;
    C.topLeftCorner<2, 2>() = a * a * u * u.transpose() + b * b * v * v.transpose();
  } else if (gst.sigma_lat_m && gst.sigma_lon_m) {
    C(0, 0) = *gst.sigma_lon_m * *gst.sigma_lon_m;
    C(1, 1) = *gst.sigma_lat_m * *gst.sigma_lat_m;
  } else {
    return std::nullopt;
  }
  C(2, 2) = *gst.sigma_alt_m * *gst.sigma_alt_m;
  return C;
}

std::optional<Eigen::Matrix3d> covariance_from_dops(std::optional<double> hdop,
                                                    std::optional<double> vdop,
                                                    std::optional<double> pdop, double uere_m,
                                                    double vertical_to_horizontal) {
  if (!hdop) return std::nullopt;
  double v = 0.0;
  if (vdop)
    v = *vdop;
  else if (pdop && *pdop >= *hdop)
    v = std::sqrt(*pdop * *pdop - *hdop * *hdop);
  else
    v = vertical_to_horizontal * *hdop;
  const double h2 = *hdop * *hdop * uere_m * uere_m / 2.0;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  C(0, 0) = h2;
  C(1, 1) = h2;
  C(2, 2) = v * v * uere_m * uere_m;
  return C;
}

}  // namespace geoposed::drivers
