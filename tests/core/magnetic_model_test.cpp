// The World Magnetic Model against NOAA's published test values, and the COF parser's
// errors.
#include "geoposed/core/magnetic_model.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "geoposed/core/error.hpp"

namespace geoposed {
namespace {

// NOAA's WMM2025 test values (WMM2025_TEST_VALUES.txt, the WMM2025 report's table): date,
// height above the ellipsoid [km], latitude, longitude [deg]; X (north), Y (east), Z (down)
// [nT], printed to 0.1 nT; declination D and inclination I [deg] to 0.01 deg (I of the
// 2027.5 rows is not copied here: NaN, not checked).
struct NoaaRow {
  double year, height_km, lat, lon, X, Y, Z, I, D;
};
constexpr double kNotCopied = std::numeric_limits<double>::quiet_NaN();
constexpr NoaaRow kNoaa[] = {
    {2025.0, 0, 80, 0, 6521.6, 145.9, 54791.5, 83.21, 1.28},
    {2025.0, 0, 0, 120, 39677.8, -109.6, -10580.2, -14.93, -0.16},
    {2025.0, 0, -80, 240, 6117.5, 15751.9, -52022.5, -72.00, 68.78},
    {2025.0, 100, 80, 0, 6216.0, 92.4, 52598.8, 83.26, 0.85},
    {2025.0, 100, 0, 120, 37688.6, -96.2, -10152.1, -15.08, -0.15},
    {2025.0, 100, -80, 240, 5907.6, 14780.3, -49540.7, -72.19, 68.21},
    {2027.5, 0, 80, 0, 6500.8, 294.5, 54869.4, kNotCopied, 2.59},
    {2027.5, 0, 0, 120, 39701.6, -167.4, -10381.8, kNotCopied, -0.24},
    {2027.5, 0, -80, 240, 6200.7, 15730.3, -51783.7, kNotCopied, 68.49},
};

TEST(MagneticFieldModel, Wmm2025MatchesNoaasTestValues) {
  const MagneticFieldModel wmm = MagneticFieldModel::wmm2025();
  EXPECT_EQ(wmm.name(), "WMM-2025");
  EXPECT_EQ(wmm.epoch(), 2025.0);
  EXPECT_EQ(wmm.valid_until(), 2030.0);
  EXPECT_EQ(wmm.degree(), 12);
  for (const NoaaRow& r : kNoaa) {
    SCOPED_TRACE(::testing::Message() << r.year << " " << r.height_km << " km " << r.lat << ", "
                                      << r.lon);
    const MagneticElements e = wmm.field({r.lat, r.lon, r.height_km * 1000.0}, r.year);
    EXPECT_NEAR(e.b_ENU_nT.y(), r.X, 0.06);   // north
    EXPECT_NEAR(e.b_ENU_nT.x(), r.Y, 0.06);   // east
    EXPECT_NEAR(-e.b_ENU_nT.z(), r.Z, 0.06);  // down
    EXPECT_NEAR(e.declination_deg, r.D, 0.006);
    if (!std::isnan(r.I)) {
      EXPECT_NEAR(e.inclination_deg, r.I, 0.006);
    }
    EXPECT_NEAR(e.total_intensity_nT, std::hypot(r.X, r.Y, r.Z), 0.1);
    EXPECT_TRUE(e.in_validity_period);
  }
}

TEST(MagneticFieldModel, SecularVariationIsLinearAndFlaggedOutsideItsPeriod) {
  const MagneticFieldModel wmm = MagneticFieldModel::wmm2025();
  const Geodetic graz{47.07, 15.44, 400.0};
  const MagneticElements a = wmm.field(graz, 2025.0), b = wmm.field(graz, 2027.0);
  EXPECT_NEAR((b.b_ENU_nT - a.b_ENU_nT - 2.0 * a.b_dot_ENU_nT).norm(), 0.0, 1e-6);
  // Central Europe: declination a few degrees east, inclination about 64 deg, ~48 uT.
  EXPECT_GT(a.declination_deg, 3.0);
  EXPECT_LT(a.declination_deg, 7.0);
  EXPECT_NEAR(a.inclination_deg, 64.0, 2.0);
  EXPECT_NEAR(a.total_intensity_nT, 48500.0, 1500.0);
  EXPECT_FALSE(wmm.field(graz, 2031.0).in_validity_period);
  EXPECT_FALSE(wmm.field(graz, 2024.5).in_validity_period);
}

TEST(MagneticFieldModel, TheCompiledInCoefficientsAreNoaasFile) {
  std::ifstream f(GEOPOSED_WMM2025_COF_PATH);
  ASSERT_TRUE(f.good()) << GEOPOSED_WMM2025_COF_PATH;
  std::stringstream text;
  text << f.rdbuf();
  const MagneticFieldModel from_file =
      MagneticFieldModel::from_cof(text.str(), GEOPOSED_WMM2025_COF_PATH);
  const MagneticFieldModel compiled = MagneticFieldModel::wmm2025();
  for (const NoaaRow& r : kNoaa) {
    const Geodetic at{r.lat, r.lon, r.height_km * 1000.0};
    EXPECT_EQ(compiled.field(at, r.year).b_ENU_nT, from_file.field(at, r.year).b_ENU_nT);
  }
}

void expect_error(const std::string& text, std::size_t line, const std::string& what) {
  try {
    MagneticFieldModel::from_cof(text, "model.cof");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.cof"), std::string::npos) << e.what();
  }
}

TEST(MagneticFieldModel, BadFilesNameTheLine) {
  const std::string head = "    2025.0            WMM-2025     11/13/2024\n";
  const std::string n1 = "  1  0  -29351.8       0.0       12.0        0.0\n"
                         "  1  1   -1410.8    4545.4        9.7      -21.5\n";
  const std::string end = "999999999999999999999999999999999999999999999999\n";
  EXPECT_NO_THROW(MagneticFieldModel::from_cof(head + n1 + end, "model.cof"));
  expect_error("", 0, "no WMM.COF header");
  expect_error("WMM-2025 2025.0\n" + n1 + end, 1, "expected a WMM.COF header");
  expect_error(head + "  1  0  -29351.8  0.0  12.0\n" + end, 2, "6 numbers");
  expect_error(head + "  1  0  -29351.8  0.0  12.0  0.0  7\n" + end, 2, "6 numbers");
  expect_error(head + n1 + "  2  3  1 1 1 1\n" + end, 4, "out of range");
  expect_error(head + n1 + "  1  1  1 1 1 1\n" + end, 4, "given twice");
  expect_error(head + n1 + "  1  1  nan 1 1 1\n" + end, 4, "");
  expect_error(head + n1, 0, "no closing line");
  expect_error(head + n1 + "  2  0  1 0 0 0\n" + end, 0, "coefficients missing");
}

TEST(MagneticFieldModel, DecimalYears) {
  EXPECT_EQ(decimal_year(2025, 1, 1), 2025.0);
  EXPECT_NEAR(decimal_year(2026, 12, 18), 2026.0 + 351.0 / 365.0, 1e-12);
  EXPECT_NEAR(decimal_year(2028, 7, 2), 2028.0 + 183.0 / 366.0, 1e-12);  // a leap year
  // 2026-12-18T12:00:00Z
  EXPECT_NEAR(decimal_year_of_unix_ns(1797595200LL * 1'000'000'000LL), 2026.0 + 351.5 / 365.0,
              1e-9);
}

}  // namespace
}  // namespace geoposed
