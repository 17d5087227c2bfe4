// gpsd reports and NMEA sentences generated from a fused state.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "geoposed/drivers/nmea/geoid.hpp"
#include "geoposed/drivers/nmea/tpv_json.hpp"
#include "geoposed/drivers/nmea/writer.hpp"
#include "geoposed/service/gpsd_reports.hpp"

namespace geoposed::service {
namespace {

using nlohmann::json;

FusedState state() {
  FusedState s;
  s.origin = {48.0, 11.0, 500.0};
  s.pose.t_ns = 10;
  s.pose.initialised = true;
  s.pose.p_WX = Eigen::Vector3d(0, 0, 0);
  return s;
}

TEST(GpsdReports, TpvLeavesOutWhatIsUnknown) {
  const json j = json::parse(tpv_json(state()));
  EXPECT_EQ(j["class"], "TPV");
  EXPECT_EQ(j["mode"], 3);
  EXPECT_DOUBLE_EQ(j["lat"].get<double>(), 48.0);
  EXPECT_DOUBLE_EQ(j["altHAE"].get<double>(), 500.0);
  for (const char* k : {"time", "epx", "epy", "epv", "eph", "sep", "speed", "track", "status"})
    EXPECT_FALSE(j.contains(k)) << k;
}

TEST(GpsdReports, TpvGeoidFromTheFixElseEgm96) {
  const auto n = drivers::nmea::egm96_separation_m(48.0, 11.0);
  ASSERT_TRUE(n) << drivers::nmea::egm96_unavailable_reason();
  json j = json::parse(tpv_json(state()));  // no fix: the model's separation
  EXPECT_NEAR(j["geoidSep"].get<double>(), *n, 1e-3);
  EXPECT_NEAR(j["altMSL"].get<double>(), 500.0 - *n, 1e-4);
  EXPECT_NEAR(j["alt"].get<double>(), 500.0 - *n, 1e-4);
  FusedState s = state();
  GnssFix f;
  f.mode = GnssFixMode::k3D;
  f.quality = GnssQuality::kGps;
  f.geoid_separation_m = 47.25;  // the receiver's own
  s.fix = f;
  j = json::parse(tpv_json(s));
  EXPECT_NEAR(j["geoidSep"].get<double>(), 47.25, 1e-9);
  EXPECT_NEAR(j["altMSL"].get<double>(), 452.75, 1e-9);
}

TEST(GpsdReports, TpvErrorsFromCovarianceAndVelocity) {
  FusedState s = state();
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Identity() * 0.01;
  P(0, 0) = 4.0;  // east sigma 2 m
  s.pose.covariance = P;
  s.pose.v_WX = Eigen::Vector3d(-3, 0, 0.5);  // going west
  s.utc_unix_ns = 1'797'000'000'123'000'000LL;
  const json j = json::parse(tpv_json(s));
  EXPECT_NEAR(j["epx"].get<double>(), 1.96 * 2.0, 1e-3);
  EXPECT_NEAR(j["epy"].get<double>(), 1.96 * 0.1, 1e-3);
  EXPECT_NEAR(j["epv"].get<double>(), 1.96 * 0.1, 1e-3);
  EXPECT_NEAR(j["eph"].get<double>(), 1.96 * std::sqrt(4.01), 1e-3);
  EXPECT_NEAR(j["sep"].get<double>(), 1.96 * std::sqrt(4.02), 1e-3);
  EXPECT_NEAR(j["track"].get<double>(), 270.0, 1e-6);
  EXPECT_NEAR(j["speed"].get<double>(), 3.0, 1e-6);
  EXPECT_NEAR(j["climb"].get<double>(), 0.5, 1e-6);
  EXPECT_EQ(j["time"], "2026-12-11T14:40:00.123Z");
  // gpsd's order: class first; nothing of ours in TPV
  const std::string raw = tpv_json(s);
  EXPECT_EQ(raw.rfind("{\"class\":\"TPV\",\"device\":", 0), 0u) << raw;
  EXPECT_EQ(raw.find("geoposed_"), std::string::npos);
}

TEST(GpsdReports, AttWithoutCameraUsesTheBodyAxes) {
  FusedState s = state();
  // body x towards north-east, nose 10 degrees up
  s.pose.q_WX = Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-10 * std::numbers::pi / 180, Eigen::Vector3d::UnitY());
  const json j = json::parse(att_json(s));
  EXPECT_NEAR(j["heading"].get<double>(), 45.0, 1e-3);
  EXPECT_NEAR(j["pitch"].get<double>(), 10.0, 1e-3);
  EXPECT_NEAR(j["roll"].get<double>(), 0.0, 1e-3);
}

/// The camera's rotation in W for a camera filming towards `bearing_deg` (clockwise from
/// north), `up_deg` above the horizon, turned `roll_deg` about its optical axis (right
/// side down positive): C's x image right, y image down, z the optical axis.
Eigen::Quaterniond q_WC_filming(double bearing_deg, double up_deg, double roll_deg) {
  const double d = std::numbers::pi / 180;
  Eigen::Matrix3d R_W_C0;  // north, level, upright
  R_W_C0.col(0) = Eigen::Vector3d(1, 0, 0);
  R_W_C0.col(1) = Eigen::Vector3d(0, 0, -1);
  R_W_C0.col(2) = Eigen::Vector3d(0, 1, 0);
  return Eigen::AngleAxisd(-bearing_deg * d, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(up_deg * d, Eigen::Vector3d::UnitX()) * Eigen::Quaterniond(R_W_C0) *
         Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitZ());
}

TEST(GpsdReports, AttOfAHandHeldDeviceFromItsCamera) {
  // A phone-style IMU (x right, y up, z out of the screen) with the back camera looking
  // along -z_B: held upright it read roll ~90 degrees when its x axis was taken as forward.
  Eigen::Matrix3d R_B_C;
  R_B_C.col(0) = Eigen::Vector3d(1, 0, 0);   // image right = body x
  R_B_C.col(1) = Eigen::Vector3d(0, -1, 0);  // image down = -body y
  R_B_C.col(2) = Eigen::Vector3d(0, 0, -1);  // optical axis = -body z
  const Eigen::Quaterniond q_BC(R_B_C);
  struct Case {
    double bearing, up, roll;
  };
  for (const Case c : {Case{0, 0, 0}, Case{120, 0, 0}, Case{300, 15, 0}, Case{45, -20, 8},
                       Case{200, 5, -30}}) {
    FusedState s = state();
    s.q_BC = q_BC;
    s.pose.q_WX = q_WC_filming(c.bearing, c.up, c.roll) * q_BC.inverse();
    const json j = json::parse(att_json(s));
    const std::string where = fmt::format("bearing {} up {} roll {}", c.bearing, c.up, c.roll);
    EXPECT_NEAR(j["heading"].get<double>(), c.bearing, 1e-3) << where;
    EXPECT_NEAR(j["pitch"].get<double>(), c.up, 1e-3) << where;
    EXPECT_NEAR(j["roll"].get<double>(), c.roll, 1e-3) << where;
  }
}

TEST(GpsdReports, TpvIsTheDecodersTpvForTheSameFix) {
  // A fix as `gnss decode` prints it, and the endpoint's TPV of a fused state that is
  // exactly that fix (position, covariance, velocity, UTC): the same bytes.
  GnssFix f;
  f.mode = GnssFixMode::k3D;
  f.quality = GnssQuality::kDgps;
  f.utc_unix_ns = 1'718'323'197'250'000'000LL;
  f.position = Geodetic{47.0706, 8.5652, 401.4};
  f.height_known = true;
  f.altitude_msl_m = 353.8;
  f.geoid_separation_m = 47.6;
  f.speed_mps = 1.5;
  f.track_deg = 84.25;
  f.climb_mps = 0.0;
  Eigen::Matrix3d C;
  C << 1.2, 0.3, 0.0, 0.3, 0.8, 0.0, 0.0, 0.0, 4.5;
  f.cov_enu = C;
  drivers::nmea::TpvReport decoded = drivers::nmea::tpv_report(f);
  decoded.device = kGpsdDevice;

  FusedState s;
  s.origin = f.position;  // the fix at the origin: W is its local ENU frame
  s.pose.initialised = true;
  s.pose.p_WX = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;
  P.topLeftCorner<3, 3>() = C;
  s.pose.covariance = P;
  const double tr = f.track_deg.value() * std::numbers::pi / 180;
  s.pose.v_WX = Eigen::Vector3d(std::sin(tr), std::cos(tr), 0.0) * *f.speed_mps;
  s.utc_unix_ns = f.utc_unix_ns;
  s.fix = f;
  EXPECT_EQ(tpv_json(s), drivers::nmea::tpv_json(decoded));
}

TEST(GpsdReports, SkyCarriesTheDopsAndSatellites) {
  GnssFix f;
  f.hdop = 0.9;
  f.vdop = 1.4;
  f.pdop = 1.7;
  f.satellites_used = 1;
  GnssSatellite a;
  a.prn = 5;
  a.elevation_deg = 40;
  a.azimuth_deg = 120;
  a.snr_dbhz = 44;
  a.used = true;
  GnssSatellite b;
  b.prn = 12;
  f.satellites = {a, b};
  const json j = json::parse(sky_json(f));
  EXPECT_DOUBLE_EQ(j["hdop"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(j["vdop"].get<double>(), 1.4);
  EXPECT_DOUBLE_EQ(j["pdop"].get<double>(), 1.7);
  EXPECT_EQ(j["nSat"], 2);
  EXPECT_EQ(j["uSat"], 1);
  ASSERT_EQ(j["satellites"].size(), 2u);
  EXPECT_EQ(j["satellites"][0]["PRN"], 5);
  EXPECT_EQ(j["satellites"][0]["ss"], 44);
  EXPECT_EQ(j["satellites"][0]["used"], true);
  EXPECT_FALSE(j["satellites"][1].contains("el"));
  EXPECT_EQ(j["satellites"][1]["used"], false);
}

TEST(GpsdReports, NmeaSentencesAreWellFormed) {
  FusedState s = state();
  s.utc_unix_ns = 1'797'000'000'000'000'000LL;
  GnssFix f;
  f.quality = GnssQuality::kRtkFixed;
  f.mode = GnssFixMode::k3D;
  f.geoid_separation_m = 47.5;
  f.hdop = 0.7;
  f.satellites_used = 9;
  s.fix = f;
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Identity() * 0.0001;
  s.pose.covariance = P;
  const auto v = nmea_sentences(s);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].substr(0, 6), "$GPGGA");
  EXPECT_NE(v[0].find(",4800.0000000,N,01100.0000000,E,4,09,0.7,452.500,M,47.500,M,,*"),
            std::string::npos)
      << v[0];
  EXPECT_EQ(v[1].substr(0, 6), "$GPRMC");
  EXPECT_NE(v[1].find(",A,"), std::string::npos);
  EXPECT_NE(v[1].find(",111226,"), std::string::npos) << v[1];  // 2026-12-11 as ddmmyy
  EXPECT_EQ(v[2].substr(0, 6), "$GPGSA");
  EXPECT_EQ(v[3].substr(0, 6), "$GPGST");
  for (const auto& line : v) {
    ASSERT_GE(line.size(), 5u);
    EXPECT_EQ(line.substr(line.size() - 2), "\r\n");
    // A sentence the parser accepts (checksum included).
    EXPECT_TRUE(drivers::nmea::nmea_checksum_ok(line.substr(0, line.size() - 2))) << line;
  }
}

}  // namespace
}  // namespace geoposed::service
