// `geoposed magnetic` as outside tools call it (../shared/spec/cli.md): the real executable,
// its JSON against NOAA's WMM2025 test values, its errors and exit status.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "run.hpp"

namespace geoposed {
namespace {

using nlohmann::json;
using testing::run;

TEST(MagneticCli, PrintsTheModelAtAPointAsNoaasTestValuesSay) {
  // NOAA WMM2025 test values: 2025.0, 80 N 0 E, 0 km: D 1.28, I 83.21, F 55178.5 nT.
  const auto r = run({GEOPOSED_BINARY, "magnetic", "80", "0", "0", "--date", "2025-01-01", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["model"], "WMM-2025");
  EXPECT_EQ(j["date"], "2025-01-01");
  EXPECT_NEAR(j["declination_deg"].get<double>(), 1.28, 0.006);
  EXPECT_NEAR(j["inclination_deg"].get<double>(), 83.21, 0.006);
  EXPECT_NEAR(j["total_intensity_nT"].get<double>(), 55178.5, 0.1);
  EXPECT_TRUE(j["in_validity_period"].get<bool>());
  EXPECT_TRUE(r.err.empty()) << r.err;
  // 100 km up, 80 S 240 E: D 68.21, I -72.19.
  const auto up = run({GEOPOSED_BINARY, "magnetic", "-80", "240", "100000", "--date", "2025-01-01",
                       "--json"});
  ASSERT_EQ(up.exit_code, 0) << up.err;
  EXPECT_NEAR(json::parse(up.out)["declination_deg"].get<double>(), 68.21, 0.006);
  EXPECT_NEAR(json::parse(up.out)["inclination_deg"].get<double>(), -72.19, 0.006);
}

TEST(MagneticCli, WithoutADateItIsTodayAndWithoutJsonOneLine) {
  const auto r = run({GEOPOSED_BINARY, "magnetic", "47.07", "15.44", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double year = json::parse(r.out)["decimal_year"].get<double>();
  EXPECT_GT(year, 2025.0);  // the tests run after the model's epoch
  const auto text = run({GEOPOSED_BINARY, "magnetic", "47.07", "15.44", "--date", "2026-06-01"});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("WMM-2025"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("(east)"), std::string::npos) << text.out;  // Graz: ~5 deg east
}

TEST(MagneticCli, BadArgumentsAreNamedAndADateOutsideTheModelIsSaid) {
  const auto bad_date = run({GEOPOSED_BINARY, "magnetic", "47", "15", "--date", "2026-02-30"});
  EXPECT_EQ(bad_date.exit_code, 2);
  EXPECT_NE(bad_date.err.find("--date: '2026-02-30' is not a date"), std::string::npos) << bad_date.err;
  const auto bad_lat = run({GEOPOSED_BINARY, "magnetic", "95", "15"});
  EXPECT_EQ(bad_lat.exit_code, 2);
  EXPECT_NE(bad_lat.err.find("LAT"), std::string::npos) << bad_lat.err;
  const auto missing = run({GEOPOSED_BINARY, "magnetic", "47"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("LON"), std::string::npos) << missing.err;
  const auto late = run({GEOPOSED_BINARY, "magnetic", "47", "15", "--date", "2031-01-01", "--json"});
  EXPECT_EQ(late.exit_code, 0) << late.err;
  EXPECT_FALSE(json::parse(late.out)["in_validity_period"].get<bool>());
  EXPECT_NE(late.err.find("outside WMM-2025's validity"), std::string::npos) << late.err;
}

}  // namespace
}  // namespace geoposed
