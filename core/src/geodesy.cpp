#include "geoposed/core/geodesy.hpp"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/UTMUPS.hpp>
#include <cctype>
#include <stdexcept>
#include <vector>

namespace geoposed {
namespace {

const GeographicLib::Geocentric& wgs84() { return GeographicLib::Geocentric::WGS84(); }

}  // namespace

Eigen::Vector3d geodetic_to_ecef(const Geodetic& g) {
  Eigen::Vector3d p;
  wgs84().Forward(g.latitude_deg, g.longitude_deg, g.height_m, p.x(), p.y(), p.z());
  return p;
}

Geodetic ecef_to_geodetic(const Eigen::Vector3d& p) {
  Geodetic g;
  wgs84().Reverse(p.x(), p.y(), p.z(), g.latitude_deg, g.longitude_deg, g.height_m);
  return g;
}

namespace {

/// R_ECEF_L of the ENU frame L at `at` (and `at` in ECEF): GeographicLib returns the
/// rotation M with v_ecef = M * v_enu (row-major 3x3).
Eigen::Matrix3d R_ECEF_enu(const Geodetic& at, Eigen::Vector3d& p_ECEF) {
  std::vector<double> M(9);
  wgs84().Forward(at.latitude_deg, at.longitude_deg, at.height_m, p_ECEF.x(), p_ECEF.y(),
                  p_ECEF.z(), M);
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = M[3 * r + c];
  return R;
}

}  // namespace

EnuFrame::EnuFrame(const Geodetic& origin)
    : origin_(origin), R_ECEF_W_(R_ECEF_enu(origin, p_ECEF_W_)) {}

Eigen::Matrix3d EnuFrame::R_W_L(const Geodetic& at) const {
  Eigen::Vector3d p_ECEF;
  return R_ECEF_W_.transpose() * R_ECEF_enu(at, p_ECEF);
}

Eigen::Vector3d EnuFrame::ecef_to_enu(const Eigen::Vector3d& p_ecef) const {
  return R_ECEF_W_.transpose() * (p_ecef - p_ECEF_W_);
}

Eigen::Vector3d EnuFrame::enu_to_ecef(const Eigen::Vector3d& p_W) const {
  return R_ECEF_W_ * p_W + p_ECEF_W_;
}

Eigen::Vector3d EnuFrame::to_enu(const Geodetic& g) const {
  return ecef_to_enu(geodetic_to_ecef(g));
}

Geodetic EnuFrame::to_geodetic(const Eigen::Vector3d& p_W) const {
  return ecef_to_geodetic(enu_to_ecef(p_W));
}

UtmCoordinate geodetic_to_utm(const Geodetic& g, std::optional<int> zone) {
  UtmCoordinate u;
  const int setzone = zone ? *zone : GeographicLib::UTMUPS::STANDARD;
  GeographicLib::UTMUPS::Forward(g.latitude_deg, g.longitude_deg, u.zone, u.northern, u.easting_m,
                                 u.northing_m, u.convergence_deg, u.scale, setzone);
  u.height_m = g.height_m;
  return u;
}

Geodetic utm_to_geodetic(const UtmCoordinate& u) {
  Geodetic g;
  double gamma = 0, k = 0;
  GeographicLib::UTMUPS::Reverse(u.zone, u.northern, u.easting_m, u.northing_m, g.latitude_deg,
                                 g.longitude_deg, gamma, k);
  g.height_m = u.height_m;
  return g;
}

bool parse_utm_zone(const std::string& text, int& zone, bool& northern) {
  try {
    std::string upper;
    for (char c : text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (upper == "UPSN" || upper == "UPSS") {
      zone = GeographicLib::UTMUPS::UPS;
      northern = upper.back() == 'N';
      return true;
    }
    if (upper.size() < 2) return false;
    const char hemi = upper.back();
    if (hemi != 'N' && hemi != 'S') return false;
    const std::string digits = upper.substr(0, upper.size() - 1);
    if (digits.empty() || digits.size() > 2) return false;
    for (char c : digits)
      if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    const int z = std::stoi(digits);
    if (z < GeographicLib::UTMUPS::MINUTMZONE || z > GeographicLib::UTMUPS::MAXUTMZONE)
      return false;
    zone = z;
    northern = hemi == 'N';
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace geoposed
