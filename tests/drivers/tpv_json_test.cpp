// TPV JSON formatting: field presence by mode, gpsd's status values, number formats,
// the error estimates' scale, the ISO 8601 formatter.

#include "geoposed/drivers/nmea/tpv_json.hpp"

#include <gtest/gtest.h>

namespace geoposed::drivers::nmea {
namespace {

TEST(TpvJson, FieldsSignsAndDecimals) {
  GnssFix f;
  f.mode = GnssFixMode::k3D;
  f.quality = GnssQuality::kRtkFloat;
  f.utc_unix_ns = 1718323197'123'900'000LL;  // 2024-06-13T23:59:57.1239Z, truncated to ms
  f.position = Geodetic{-33.4489, -70.6693, -0.00004};
  f.height_known = true;
  f.altitude_msl_m = -25.5;
  f.geoid_separation_m = 25.49996;
  f.speed_mps = 0.0;
  f.track_deg = 359.99995;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  C.diagonal() << 0.25, 1.0, 4.0;  // sigma E, N, U = 0.5, 1, 2 m
  f.cov_enu = C;
  std::string s;
  append_tpv_json(f, 42, s);
  // gpsd 3.22's field order; epx = 1.96 sigma_E, eph = 1.96 sqrt(1.25), sep = 1.96 sqrt(5.25)
  EXPECT_EQ(s,
            "{\"class\":\"TPV\",\"status\":4,\"mode\":3,\"time\":\"2024-06-13T23:59:57.123Z\","
            "\"lat\":-33.448900000,\"lon\":-70.669300000,\"altHAE\":0.0000,\"altMSL\":-25.5000,"
            "\"alt\":-25.5000,\"epx\":0.980,\"epy\":1.960,\"epv\":3.920,\"track\":360.0000,"
            "\"speed\":0.000,\"geoidSep\":25.500,\"eph\":2.191,\"sep\":4.491,\"rx_time_ns\":42}");
}

TEST(TpvJson, NoFixAndTwoD) {
  GnssFix f;
  f.mode = GnssFixMode::kNoFix;
  f.quality = GnssQuality::kDgps;
  std::string s;
  append_tpv_json(f, std::nullopt, s);
  EXPECT_EQ(s, "{\"class\":\"TPV\",\"mode\":1}");  // no time without a date, no status
  f.mode = GnssFixMode::k2D;
  f.quality = GnssQuality::kGps;
  f.position = Geodetic{1.5, 2.5, 100.0};
  f.height_known = true;
  f.altitude_msl_m = 90.0;
  f.cov_enu = Eigen::Matrix3d::Identity();
  s.clear();
  append_tpv_json(f, std::nullopt, s);
  // 2D: no altitudes, no vertical errors
  EXPECT_EQ(s,
            "{\"class\":\"TPV\",\"mode\":2,\"lat\":1.500000000,\"lon\":2.500000000,"
            "\"epx\":1.960,\"epy\":1.960,\"eph\":2.772}");
  EXPECT_EQ(tpv_status(GnssQuality::kRtkFixed), 3);
  EXPECT_EQ(tpv_status(GnssQuality::kEstimated), 5);  // gpsd 3.22: DR is 5 (6 is GNSS+DR)
  EXPECT_EQ(tpv_status(GnssQuality::kGps), 0);
}

TEST(TpvJson, ReportWithDeviceAndNothingUnknown) {
  TpvReport r;
  r.device = "geoposed";
  r.mode = 3;
  r.lat_deg = 10.0;
  r.lon_deg = 20.0;
  r.alt_hae_m = 5.0;  // no geoid: no altMSL, alt, geoidSep
  EXPECT_EQ(tpv_json(r),
            "{\"class\":\"TPV\",\"device\":\"geoposed\",\"mode\":3,\"lat\":10.000000000,"
            "\"lon\":20.000000000,\"altHAE\":5.0000}");
}

TEST(Iso8601, MillisecondsTruncatedAndDatesAroundTheEpoch) {
  EXPECT_EQ(iso8601_utc(0), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(iso8601_utc(999'999'999), "1970-01-01T00:00:00.999Z");
  EXPECT_EQ(iso8601_utc(-1), "1969-12-31T23:59:59.999Z");  // floor, not towards zero
  EXPECT_EQ(iso8601_utc(951'782'400'000'000'000LL), "2000-02-29T00:00:00.000Z");
  EXPECT_EQ(iso8601_utc(4'102'444'799'000'000'000LL), "2099-12-31T23:59:59.000Z");
}

}  // namespace
}  // namespace geoposed::drivers::nmea
