#include "geoposed/core/geodesy.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace geoposed {
namespace {

// Reference values are the ones GeographicLib's own documentation and examples give
// (examples/example-Geocentric.cpp, example-LocalCartesian.cpp, the GeoConvert manual).

TEST(Geodesy, EcefMatchesGeographicLibExample) {
  // example-Geocentric.cpp: Mt Everest 27.99 86.93 8820 -> "302 5636 2980" (km, rounded).
  const Eigen::Vector3d p = geodetic_to_ecef({27.99, 86.93, 8820});
  EXPECT_EQ(std::floor(p.x() / 1000 + 0.5), 302);
  EXPECT_EQ(std::floor(p.y() / 1000 + 0.5), 5636);
  EXPECT_EQ(std::floor(p.z() / 1000 + 0.5), 2980);
}

TEST(Geodesy, EnuMatchesGeographicLibLocalCartesianExample) {
  // example-LocalCartesian.cpp: origin Paris (48 50', 2 20', 0), Calais (50.9, 1.8, 0)
  // -> "-37518.6 229949.7 -4260.43".
  const EnuFrame paris({48 + 50 / 60.0, 2 + 20 / 60.0, 0});
  const Eigen::Vector3d p = paris.to_enu({50.9, 1.8, 0});
  EXPECT_NEAR(p.x(), -37518.6, 0.1);
  EXPECT_NEAR(p.y(), 229949.7, 0.1);
  EXPECT_NEAR(p.z(), -4260.43, 0.1);
}

TEST(Geodesy, UtmMatchesGeoConvertManual) {
  // GeoConvert manual: "echo 33.3 44.4 | GeoConvert -u" -> "38n 444140.54 3684706.36".
  const UtmCoordinate u = geodetic_to_utm({33.3, 44.4, 0});
  EXPECT_EQ(u.zone, 38);
  EXPECT_TRUE(u.northern);
  EXPECT_NEAR(u.easting_m, 444140.54, 0.01);
  EXPECT_NEAR(u.northing_m, 3684706.36, 0.01);
}

TEST(Geodesy, GeodeticEcefRoundTripBelowAMillimetre) {
  for (const Geodetic g : {Geodetic{47.0707, 15.4395, 353.8}, Geodetic{-33.86, 151.21, 30},
                           Geodetic{89.9, 10, 100}, Geodetic{0, -179.9, -50}}) {
    const Geodetic back = ecef_to_geodetic(geodetic_to_ecef(g));
    EXPECT_LT((geodetic_to_ecef(back) - geodetic_to_ecef(g)).norm(), 1e-3);
    EXPECT_NEAR(back.height_m, g.height_m, 1e-3);
  }
}

TEST(Geodesy, EnuAxesPointEastNorthUp) {
  const Geodetic graz{47.0707, 15.4395, 353.8};
  const EnuFrame W(graz);
  const Eigen::Vector3d north =
      W.to_enu({graz.latitude_deg + 1e-4, graz.longitude_deg, graz.height_m});
  const Eigen::Vector3d east =
      W.to_enu({graz.latitude_deg, graz.longitude_deg + 1e-4, graz.height_m});
  const Eigen::Vector3d up = W.to_enu({graz.latitude_deg, graz.longitude_deg, graz.height_m + 10});
  EXPECT_GT(north.y(), 11.0);  // 1e-4 deg latitude ~ 11.1 m
  EXPECT_NEAR(north.x(), 0.0, 1e-6);
  EXPECT_GT(east.x(), 7.0);  // ~ 7.6 m at 47 deg
  EXPECT_NEAR(east.y(), 0.0, 1e-3);
  EXPECT_NEAR(up.z(), 10.0, 1e-6);
  EXPECT_TRUE(W.R_ECEF_W().transpose().isApprox(W.R_ECEF_W().inverse(), 1e-12));
}

TEST(Geodesy, RotationFromLocalEnuIntoWIsExactFarAway) {
  // 50 km east: the local ENU frames differ by ~0.45 deg about the local north axis.
  const EnuFrame W(Geodetic{47.0, 15.0, 0.0});
  EXPECT_LT((W.R_W_L(W.origin()) - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  constexpr double kDeg = std::numbers::pi / 180;
  const double dlon_deg = 50.0 / (111.32 * std::cos(47.0 * kDeg));
  const Geodetic far{47.0, 15.0 + dlon_deg, 0.0};
  const Eigen::Matrix3d R = W.R_W_L(far);
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Same latitude: the two frames differ by the longitude difference about the Earth's
  // axis, which in W is (0, cos(lat), sin(lat)).
  const Eigen::AngleAxisd aa(R);
  EXPECT_NEAR(aa.angle(), dlon_deg * kDeg, 1e-12);
  EXPECT_NEAR(std::abs(aa.axis().dot(Eigen::Vector3d(0, std::cos(47 * kDeg), std::sin(47 * kDeg)))),
              1.0, 1e-12);
  // Cross-check with positions: the local axes, 1 m along each from `far`, mapped into W.
  const EnuFrame L(far);
  const Eigen::Vector3d o = W.ecef_to_enu(L.enu_to_ecef(Eigen::Vector3d::Zero()));
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = W.ecef_to_enu(L.enu_to_ecef(Eigen::Vector3d::Unit(k)));
    EXPECT_LT(((e - o) - R.col(k)).norm(), 1e-9) << k;
  }
  EXPECT_GT(R.col(2).x(), 0.005);  // the far up axis tilts towards +East in W
}

TEST(Geodesy, EnuRoundTripTenKilometresAwayBelowAMillimetre) {
  const EnuFrame W({47.0707, 15.4395, 353.8});
  for (const Eigen::Vector3d& p_W :
       {Eigen::Vector3d(10000, 0, 0), Eigen::Vector3d(-7071, 7071, 150),
        Eigen::Vector3d(0, -10000, -20), Eigen::Vector3d(0.3, 0.2, 1.1)}) {
    const Geodetic g = W.to_geodetic(p_W);
    EXPECT_LT((W.to_enu(g) - p_W).norm(), 1e-3) << p_W.transpose();
  }
  // 10 km east, the ellipsoid falls away below the tangent plane by ~ d^2 / 2R ~ 7.8 m.
  const Geodetic far = W.to_geodetic(Eigen::Vector3d(10000, 0, 0));
  EXPECT_NEAR(far.height_m - 353.8, 7.85, 0.05);
}

TEST(Geodesy, UtmRoundTripAndZoneChoice) {
  const Geodetic graz{47.0707, 15.4395, 353.8};
  const UtmCoordinate u = geodetic_to_utm(graz);
  EXPECT_EQ(u.zone, 33);
  EXPECT_TRUE(u.northern);
  const Geodetic back = utm_to_geodetic(u);
  EXPECT_LT((geodetic_to_ecef(back) - geodetic_to_ecef(graz)).norm(), 1e-3);
  // A forced neighbouring zone still round-trips.
  const UtmCoordinate u32 = geodetic_to_utm(graz, 32);
  EXPECT_EQ(u32.zone, 32);
  EXPECT_GT(u32.easting_m, u.easting_m);
  EXPECT_LT((geodetic_to_ecef(utm_to_geodetic(u32)) - geodetic_to_ecef(graz)).norm(), 1e-3);
  // Norway exception: 60N 5E is in 32V, not 31.
  EXPECT_EQ(geodetic_to_utm({60, 5, 0}).zone, 32);
  // Polar: UPS.
  EXPECT_EQ(geodetic_to_utm({85, 0, 0}).zone, 0);
}

TEST(Geodesy, ParsesZoneDesignations) {
  int zone = -1;
  bool north = false;
  ASSERT_TRUE(parse_utm_zone("33N", zone, north));
  EXPECT_EQ(zone, 33);
  EXPECT_TRUE(north);
  ASSERT_TRUE(parse_utm_zone("1s", zone, north));
  EXPECT_EQ(zone, 1);
  EXPECT_FALSE(north);
  ASSERT_TRUE(parse_utm_zone("upsn", zone, north));
  EXPECT_EQ(zone, 0);
  for (const char* bad : {"", "N", "61N", "0N", "33", "33X", "3a3N"})
    EXPECT_FALSE(parse_utm_zone(bad, zone, north)) << bad;
}

}  // namespace
}  // namespace geoposed
