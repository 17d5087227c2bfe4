#pragma once
// Geodesy on the WGS84 ellipsoid, by GeographicLib.
//
// Frames: geodetic (latitude, longitude, ellipsoidal height), ECEF, local ENU tangent
// frame at an origin (the world frame W of a session), and UTM/UPS grid coordinates.

#include <Eigen/Core>
#include <optional>
#include <string>

namespace geoposed {

/// A WGS84 geodetic position. Height is ellipsoidal (HAE), not above mean sea level.
struct Geodetic {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double height_m = 0.0;
};

/// WGS84 geodetic -> Earth-centred, Earth-fixed [m].
Eigen::Vector3d geodetic_to_ecef(const Geodetic& g);
/// ECEF [m] -> WGS84 geodetic.
Geodetic ecef_to_geodetic(const Eigen::Vector3d& p_ecef);

/// The local East-North-Up tangent frame at a fixed origin: the session world frame W.
/// Exact (no flat-earth approximation): it goes through ECEF, so a point 10 km away is
/// as exact as one at the origin.
class EnuFrame {
 public:
  explicit EnuFrame(const Geodetic& origin);

  const Geodetic& origin() const { return origin_; }

  Eigen::Vector3d to_enu(const Geodetic& g) const;
  Geodetic to_geodetic(const Eigen::Vector3d& p_W) const;
  Eigen::Vector3d ecef_to_enu(const Eigen::Vector3d& p_ecef) const;
  Eigen::Vector3d enu_to_ecef(const Eigen::Vector3d& p_W) const;

  /// Rotation taking ENU vectors at the origin into ECEF: v_ecef = R_ECEF_W * v_W.
  const Eigen::Matrix3d& R_ECEF_W() const { return R_ECEF_W_; }

  /// The rotation from the local ENU frame L at `at` into W: v_W = R_W_L(at) * v_L
  /// (GeographicLib's frames; its transpose is R_L_W). Identity at the origin; away from
  /// it the two frames differ by the angle between the verticals (about 1 mrad per
  /// 6.4 km). The one place geoposed computes this rotation: fix covariances and
  /// velocities (ENU at the fix) into W, poses into GeoPose's or gpsd's local frame.
  Eigen::Matrix3d R_W_L(const Geodetic& at) const;

 private:
  Geodetic origin_;
  Eigen::Vector3d p_ECEF_W_;  // origin in ECEF
  Eigen::Matrix3d R_ECEF_W_;
};

/// UTM (zones 1-60) or UPS (zone 0) grid coordinates.
struct UtmCoordinate {
  int zone = 0;          ///< 1..60 for UTM, 0 for UPS
  bool northern = true;  ///< hemisphere
  double easting_m = 0.0;
  double northing_m = 0.0;
  double height_m = 0.0;  ///< ellipsoidal height, passed through
  double convergence_deg =
      0.0;             ///< meridian convergence: bearing of grid north, clockwise from true north
  double scale = 1.0;  ///< point scale factor
};

/// Geodetic -> UTM/UPS. With no zone the standard zone is chosen (including the Norway
/// and Svalbard exceptions); a given zone (1..60, or 0 for UPS) forces it.
UtmCoordinate geodetic_to_utm(const Geodetic& g, std::optional<int> zone = std::nullopt);
/// UTM/UPS -> geodetic.
Geodetic utm_to_geodetic(const UtmCoordinate& u);

/// Parses a zone designation such as "33N", "33n", "33S" or "UPSN" / "UPSS".
/// Returns false if it is not one.
bool parse_utm_zone(const std::string& text, int& zone, bool& northern);

}  // namespace geoposed
