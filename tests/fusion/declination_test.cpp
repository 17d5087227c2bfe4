// Where the magnetometer's true north comes from: the calibration's declination, else the
// receiver's (RMC magnetic variation), else the World Magnetic Model at the first fix.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geoposed/core/magnetic_model.hpp"
#include "geoposed/fusion/estimator.hpp"

namespace geoposed::fusion {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const Geodetic kGraz{47.070714, 15.438129, 353.0};

EstimatorConfig config_at_graz() {
  return EstimatorConfig::from_calibration(SessionCalibration{}, EnuFrame(kGraz));
}

GnssFix fix_at(const Geodetic& g) {
  GnssFix f;
  f.t_ns = 1'000'000'000;
  f.mode = GnssFixMode::k3D;
  f.quality = GnssQuality::kGps;
  f.position = g;
  f.cov_enu = Eigen::Vector3d(4.0, 4.0, 9.0).asDiagonal();
  f.hdop = 1.0;
  f.satellites_used = 10;
  return f;
}

TEST(Declination, WithoutCalibrationOrRmcItIsTheWorldMagneticModelsAtTheFirstFix) {
  Estimator est(config_at_graz());
  EXPECT_STREQ(est.declination_source(), "none");
  EXPECT_EQ(est.declination_rad(), 0.0);
  GnssFix f = fix_at(kGraz);
  f.utc_unix_ns = 1797595200LL * 1'000'000'000LL;  // 2026-12-18T12:00Z
  est.add_gnss(f);
  const double expected = MagneticFieldModel::wmm2025()
                              .field(kGraz, decimal_year_of_unix_ns(*f.utc_unix_ns))
                              .declination_deg;
  EXPECT_STREQ(est.declination_source(), "wmm");
  EXPECT_NEAR(est.declination_rad() / kDeg, expected, 1e-9);
  EXPECT_NEAR(expected, 5.08, 0.05);  // `geoposed magnetic 47.070714 15.438129 353 --date 2026-12-18`
  // Taken once, at the first fix: a later fix 50 km away does not move it.
  est.add_gnss(fix_at({47.5, 15.438129, 353.0}));
  EXPECT_NEAR(est.declination_rad() / kDeg, expected, 1e-9);
}

TEST(Declination, WithoutADateTheConfiguredYearElseTheModelsEpoch) {
  EstimatorConfig c = config_at_graz();
  c.mag.model_decimal_year = 2029.0;
  Estimator dated(c);
  dated.add_gnss(fix_at(kGraz));  // a GGA-only receiver: no date
  const MagneticFieldModel wmm = MagneticFieldModel::wmm2025();
  EXPECT_NEAR(dated.declination_rad() / kDeg, wmm.field(kGraz, 2029.0).declination_deg, 1e-9);
  Estimator undated(config_at_graz());
  undated.add_gnss(fix_at(kGraz));
  EXPECT_NEAR(undated.declination_rad() / kDeg, wmm.field(kGraz, 2025.0).declination_deg, 1e-9);
  EXPECT_GT(std::abs(wmm.field(kGraz, 2029.0).declination_deg - wmm.field(kGraz, 2025.0).declination_deg),
            0.1);  // the two dates do differ
}

TEST(Declination, TheReceiversVariationAndTheCalibrationOverrideTheModel) {
  Estimator rmc(config_at_graz());
  GnssFix f = fix_at(kGraz);
  f.magnetic_variation_deg = 4.9;
  rmc.add_gnss(f);
  EXPECT_STREQ(rmc.declination_source(), "rmc");
  EXPECT_NEAR(rmc.declination_rad() / kDeg, 4.9, 1e-9);

  EstimatorConfig c = config_at_graz();
  c.declination_rad = 3.0 * kDeg;
  Estimator calibrated(c);
  calibrated.add_gnss(f);
  EXPECT_STREQ(calibrated.declination_source(), "calibration");
  EXPECT_NEAR(calibrated.declination_rad() / kDeg, 3.0, 1e-9);

  EstimatorConfig off = config_at_graz();
  off.mag.declination_from_model = false;
  Estimator none(off);
  none.add_gnss(fix_at(kGraz));
  EXPECT_STREQ(none.declination_source(), "none");
  EXPECT_EQ(none.declination_rad(), 0.0);
}

// The same first fix gives the magnetometer's reference field (issue 11 session 10): the
// model's norm and inclination there, with the model's sigma and the local-anomaly
// allowance combined; reported whether or not it is used (field_prior), not without a
// magnetometer or with field_from_model off.
TEST(FieldReference, IsTheWorldMagneticModelsFieldAtTheFirstFixWithItsSigmas) {
  GnssFix f = fix_at(kGraz);
  f.utc_unix_ns = 1797595200LL * 1'000'000'000LL;  // 2026-12-18T12:00Z
  const MagneticElements wmm =
      MagneticFieldModel::wmm2025().field(kGraz, decimal_year_of_unix_ns(*f.utc_unix_ns));
  Estimator est(config_at_graz());
  EXPECT_FALSE(est.field_reference().has_value());
  est.add_gnss(f);
  ASSERT_TRUE(est.field_reference().has_value());
  const MagFieldReference r = *est.field_reference();  // a copy: compared after the next fix
  EXPECT_NEAR(r.norm_uT, wmm.total_intensity_nT * 1e-3, 1e-9);
  EXPECT_NEAR(r.norm_uT, 48.8, 0.1);  // `geoposed magnetic 47.070714 15.438129 353 --date 2026-12-18`
  EXPECT_NEAR(r.inclination_rad / kDeg, wmm.inclination_deg, 1e-9);
  const MagFieldReferenceConfig sig;
  EXPECT_NEAR(r.norm_sigma_uT, std::hypot(sig.model_norm_sigma_uT, sig.anomaly_norm_sigma_uT), 1e-12);
  EXPECT_NEAR(r.inclination_sigma_rad,
              std::hypot(sig.model_inclination_sigma_rad, sig.anomaly_inclination_sigma_rad), 1e-12);
  EXPECT_NEAR(r.vertical_up_uT(), -r.norm_uT * std::sin(r.inclination_rad), 1e-12);
  // Taken once: a later fix elsewhere does not move it.
  est.add_gnss(fix_at({-33.9, 18.4, 0.0}));
  EXPECT_EQ(est.field_reference()->norm_uT, r.norm_uT);
  EXPECT_EQ(est.field_reference()->inclination_rad, r.inclination_rad);

  EstimatorConfig off = config_at_graz();
  off.mag.field_from_model = false;
  Estimator without(off);
  without.add_gnss(f);
  EXPECT_FALSE(without.field_reference().has_value());
  EXPECT_STREQ(without.declination_source(), "wmm");  // the declination does not depend on it
  EstimatorConfig no_mag = config_at_graz();
  no_mag.mag.enabled = false;
  Estimator blind(no_mag);
  blind.add_gnss(f);
  EXPECT_FALSE(blind.field_reference().has_value());
}

}  // namespace
}  // namespace geoposed::fusion
