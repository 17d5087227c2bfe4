// The online hard-iron calibration (mag_calibration.hpp) on samples of a known field, with
// the rotations a walker gives (about the vertical, with a small wobble of the tilt).

#include "geoposed/fusion/mag_calibration.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace geoposed::fusion {
namespace {

struct Sample {
  Eigen::Vector3d m_B, up_B;
};

// A device held at a fixed tilt turning about the vertical by `turn_rad` in total, its
// tilt wobbling by ~3 deg; the field of Graz (48.5 uT, 64 deg inclination).
// With tumble_rad, the device also turns about its own x axis by that much in total (a
// hand that rotates the device in all directions, as a figure-eight calibration does).
std::vector<Sample> walk(const Eigen::Vector3d& b, double turn_rad, int n, unsigned seed,
                         double noise_uT = 0.4, double tumble_rad = 0.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  const double incl = 64.0 * std::numbers::pi / 180.0, F = 48.5;
  const Eigen::Vector3d m_W(F * std::cos(incl) * std::sin(0.08), F * std::cos(incl) * std::cos(0.08),
                            -F * std::sin(incl));
  const Eigen::Quaterniond mount(Eigen::AngleAxisd(1.2, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()));
  std::vector<Sample> out;
  for (int i = 0; i < n; ++i) {
    const double yaw = turn_rad * i / n;
    const Eigen::Quaterniond q_WB =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(0.05 * std::sin(0.37 * i), Eigen::Vector3d::UnitX()) * mount *
        Eigen::AngleAxisd(tumble_rad * i / n, Eigen::Vector3d::UnitX());
    Sample s;
    s.m_B = q_WB.conjugate() * m_W + b + noise_uT * Eigen::Vector3d(N(rng), N(rng), N(rng));
    s.up_B = q_WB.conjugate() * Eigen::Vector3d::UnitZ();
    out.push_back(s);
  }
  return out;
}

// The error of b normal to up: what the heading depends on.
Eigen::Vector3d horizontal(const Eigen::Vector3d& e, const Eigen::Vector3d& up_B) {
  const Eigen::Vector3d u = up_B.normalized();
  return e - e.dot(u) * u;
}

double mahalanobis2(const Eigen::Vector3d& e, const Eigen::Matrix3d& cov) {
  return e.dot(cov.ldlt().solve(e));
}

// Turning about the vertical only (a walker): the centre of the circle is found, b along
// the turn's axis is not (nor the field's norm and inclination). The calibration says so:
// two observable axes, the field not determined, a covariance that covers the error along
// up, and still a heading sigma below 2 deg at the walker's tilt.
TEST(MagCalibration, ATurnAboutTheVerticalFindsTheHorizontalHardIronAndSaysTheRestIsUnknown) {
  const Eigen::Vector3d b(35.0, -22.0, 48.0);
  MagCalibrator cal;
  const std::vector<Sample> samples = walk(b, 2.0 * std::numbers::pi, 2000, 3);
  for (const Sample& s : samples) cal.add(s.m_B, s.up_B, 0.01);
  ASSERT_TRUE(cal.converged());
  const MagCalibration& c = cal.calibration();
  const Eigen::Vector3d up = samples.front().up_B;
  const Eigen::Vector3d e = c.hard_iron_uT - b;
  EXPECT_LT(horizontal(e, up).norm(), 1.0) << c.hard_iron_uT.transpose();
  EXPECT_EQ(c.observable_axes, 2);
  EXPECT_FALSE(c.field_determined);
  // The error is inside its reported 3 sigma (Mahalanobis distance for 3 dof) ...
  EXPECT_LT(mahalanobis2(e, c.hard_iron_cov), 3.0 * 3.0 * 3.0);
  // ... because the covariance is wide along up (the field-strength prior), not because
  // the fit found it.
  EXPECT_GT(std::sqrt(up.dot(c.hard_iron_cov * up)), 10.0);
  EXPECT_LT(cal.heading_sigma(up), 0.035);
  // Tilted 30 deg away from the circle's axis, the unknown component turns the heading:
  // the calibration's heading sigma says so.
  const Eigen::Vector3d tilted =
      Eigen::AngleAxisd(0.5, up.unitOrthogonal()).toRotationMatrix() * up;
  EXPECT_GT(cal.heading_sigma(tilted), 0.2);
}

// Turning about all axes determines all of b, the field's norm and its inclination.
TEST(MagCalibration, TurningInAllDirectionsFindsTheWholeHardIronAndTheField) {
  const Eigen::Vector3d b(35.0, -22.0, 48.0);
  MagCalibrator cal;
  const std::vector<Sample> samples = walk(b, 2.0 * std::numbers::pi, 2000, 3, 0.4, 3.0 * std::numbers::pi);
  for (const Sample& s : samples) cal.add(s.m_B, s.up_B, 0.01);
  ASSERT_TRUE(cal.converged());
  const MagCalibration& c = cal.calibration();
  const Eigen::Vector3d e = c.hard_iron_uT - b;
  EXPECT_EQ(c.observable_axes, 3);
  EXPECT_TRUE(c.field_determined);
  EXPECT_LT(e.norm(), 1.0) << c.hard_iron_uT.transpose();
  EXPECT_LT(mahalanobis2(e, c.hard_iron_cov), 3.0 * 3.0 * 3.0);
  EXPECT_LT(std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c.hard_iron_cov).eigenvalues().maxCoeff()), 2.0);
  EXPECT_NEAR(c.field_norm_uT, 48.5, 1.0);
  EXPECT_NEAR(c.field_inclination_rad, 64.0 * std::numbers::pi / 180.0, 0.03);
}

TEST(MagCalibration, StaysUnconvergedWithoutRotationAndWhenTooFewSamples) {
  const Eigen::Vector3d b(35.0, -22.0, 48.0);
  MagCalibrator still;
  for (const Sample& s : walk(b, 0.05, 2000, 4)) still.add(s.m_B, s.up_B, 0.01);
  EXPECT_FALSE(still.converged());  // a 3 deg turn shows no centre
  EXPECT_GT(still.heading_sigma(walk(b, 0.0, 1, 1)[0].up_B), 0.1);
  MagCalibrator few;
  for (const Sample& s : walk(b, 2.0 * std::numbers::pi, 10, 5)) few.add(s.m_B, s.up_B, 0.01);
  EXPECT_FALSE(few.converged());
}

// Once converged, samples with a local disturbance (steel nearby) are not used, and the
// fit stays where it was.
TEST(MagCalibration, IgnoresALocalDisturbanceOnceConverged) {
  const Eigen::Vector3d b(-12.0, 30.0, 5.0);
  MagCalibrator cal;
  for (const Sample& s : walk(b, 2.0 * std::numbers::pi, 1000, 6)) cal.add(s.m_B, s.up_B, 0.01);
  ASSERT_TRUE(cal.converged());
  const Eigen::Vector3d before = cal.calibration().hard_iron_uT;
  int used = 0;
  const std::vector<Sample> disturbed = walk(b, 2.0 * std::numbers::pi, 500, 7);
  for (const Sample& s : disturbed)
    used += cal.add(s.m_B + Eigen::Vector3d(15.0, 0.0, -10.0), s.up_B, 0.01) ? 1 : 0;
  EXPECT_EQ(used, 0);
  EXPECT_EQ(cal.calibration().hard_iron_uT, before);
  EXPECT_LT(horizontal(cal.calibration().hard_iron_uT - b, disturbed.front().up_B).norm(), 1.0);
}

TEST(MagCalibration, AStoredConvergedCalibrationIsUsedFromTheStart) {
  MagCalibration stored;
  stored.hard_iron_uT = Eigen::Vector3d(1.0, 2.0, 3.0);
  stored.hard_iron_cov = Eigen::Matrix3d::Identity() * 0.25;
  stored.field_norm_uT = 48.5;
  stored.field_inclination_rad = 1.1;
  stored.converged = true;
  MagCalibrator cal;
  cal.set_prior(stored);
  EXPECT_TRUE(cal.converged());
  EXPECT_EQ(cal.corrected(Eigen::Vector3d(1.0, 2.0, 3.0)), Eigen::Vector3d::Zero());
}

// A restart of the service (issue 11): the calibration learned while walking a circle,
// stored, seeds a new calibrator, which goes on at the same tilt with samples that do
// not spread yet (walking straight). The stored horizontal hard iron keeps its sigma: the
// new run's small scatter does not make the stored knowledge unknown again, so the
// heading stays usable from the first sample on.
TEST(MagCalibration, AStoredCalibrationKeepsItsSigmaWhileNewSamplesDoNotSpread) {
  const Eigen::Vector3d b(35.0, -22.0, 48.0);
  MagCalibrator first;
  const std::vector<Sample> circle = walk(b, 2.0 * std::numbers::pi, 2000, 3);
  for (const Sample& s : circle) first.add(s.m_B, s.up_B, 0.01);
  ASSERT_TRUE(first.converged());
  const Eigen::Vector3d up = circle.front().up_B;
  const double sigma_stored = first.heading_sigma(up);
  ASSERT_LT(sigma_stored, 0.035);

  MagCalibrator restarted;
  restarted.set_prior(first.calibration());
  // Walking straight on: the heading turns by 0.3 rad over the samples, the tilt wobbles.
  int used = 0;
  for (const Sample& s : walk(b, 0.3, 200, 4)) used += restarted.add(s.m_B, s.up_B, 0.01);
  ASSERT_GT(used, 0);
  EXPECT_TRUE(restarted.converged());
  EXPECT_LT(restarted.heading_sigma(up), 0.035);
  EXPECT_LT(horizontal(restarted.calibration().hard_iron_uT - b, up).norm(), 1.0);
}

// The field's reference (the World Magnetic Model at the first fix, issue 11): the same
// walker's turn about the vertical, but the expected norm and inclination known to 1 uT /
// 1 deg. The vertical hard iron, which the circle cannot show, is now determined: the
// tilt equation gives u.b = m.u - Z_up. Checked on the fit's own covariance (its inverse
// is the Fisher information of samples + reference): sigma along up of a few uT instead
// of the field-strength prior's 17, the error inside it, three observable axes, and a
// device tilted away from the circle's axis keeps a usable heading.
TEST(MagCalibration, AFieldReferenceMakesTheVerticalHardIronObservableWithoutTumbling) {
  const Eigen::Vector3d b(35.0, -22.0, 48.0);
  MagFieldReference ref;
  ref.norm_uT = 48.5;
  ref.inclination_rad = 64.0 * std::numbers::pi / 180.0;
  ref.norm_sigma_uT = 1.0;
  ref.inclination_sigma_rad = 1.0 * std::numbers::pi / 180.0;
  const std::vector<Sample> samples = walk(b, 2.0 * std::numbers::pi, 2000, 3);
  MagCalibrator with, without;
  with.set_reference(ref);
  for (const Sample& s : samples) {
    with.add(s.m_B, s.up_B, 0.01);
    without.add(s.m_B, s.up_B, 0.01);
  }
  ASSERT_TRUE(with.converged());
  const MagCalibration& c = with.calibration();
  EXPECT_TRUE(c.field_referenced);
  EXPECT_FALSE(without.calibration().field_referenced);
  const Eigen::Vector3d up = samples.front().up_B.normalized();
  const Eigen::Vector3d e = c.hard_iron_uT - b;
  const double sigma_up = std::sqrt(up.dot(c.hard_iron_cov * up));
  EXPECT_LT(sigma_up, 3.0);                                               // determined ...
  EXPECT_GT(std::sqrt(up.dot(without.calibration().hard_iron_cov * up)), 10.0);  // (not without)
  EXPECT_LT(std::fabs(e.dot(up)), 3.0 * sigma_up) << c.hard_iron_uT.transpose();  // ... and right
  EXPECT_LT(horizontal(e, up).norm(), 1.0);
  EXPECT_LT(mahalanobis2(e, c.hard_iron_cov), 3.0 * 3.0 * 3.0);
  EXPECT_EQ(c.observable_axes, 3);
  EXPECT_EQ(without.calibration().observable_axes, 2);
  // The norm within the sensor scale the reference allows (MagCalibrationConfig::scale_sigma).
  EXPECT_NEAR(c.field_norm_uT, 48.5, 0.1 * 48.5);
  // Tilted 30 deg away from the circle's axis the heading stays usable (without the
  // reference it does not: the first test).
  const Eigen::Vector3d tilted =
      Eigen::AngleAxisd(0.5, up.unitOrthogonal()).toRotationMatrix() * up;
  EXPECT_LT(with.heading_sigma(tilted), 0.1);
  EXPECT_GT(without.heading_sigma(tilted), 0.2);
}

// A reference set after the samples (the first fix comes after the magnetometer's first
// samples) is used for them too; one with a sigma of 0 or no norm is refused.
TEST(MagCalibration, AReferenceSetLateAppliesToTheSamplesSoFarAndBadOnesAreRefused) {
  const Eigen::Vector3d b(-12.0, 30.0, 5.0);
  MagCalibrator cal;
  const std::vector<Sample> samples = walk(b, 2.0 * std::numbers::pi, 1000, 6);
  for (const Sample& s : samples) cal.add(s.m_B, s.up_B, 0.01);
  const Eigen::Vector3d up = samples.front().up_B.normalized();
  ASSERT_GT(std::sqrt(up.dot(cal.calibration().hard_iron_cov * up)), 10.0);
  MagFieldReference bad;
  bad.norm_uT = 48.5;
  cal.set_reference(bad);  // sigmas 0
  EXPECT_FALSE(cal.reference().has_value());
  MagFieldReference ref = bad;
  ref.inclination_rad = 64.0 * std::numbers::pi / 180.0;
  ref.norm_sigma_uT = 1.0;
  ref.inclination_sigma_rad = 0.0175;
  cal.set_reference(ref);
  ASSERT_TRUE(cal.reference().has_value());
  const MagCalibration& c = cal.calibration();
  EXPECT_LT(std::sqrt(up.dot(c.hard_iron_cov * up)), 3.0);
  EXPECT_LT(std::fabs((c.hard_iron_uT - b).dot(up)), 3.0) << c.hard_iron_uT.transpose();
}

TEST(MagCalibration, GarbageIsNotUsed) {
  MagCalibrator cal;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cal.add(Eigen::Vector3d(nan, 0, 0), Eigen::Vector3d::UnitZ(), 0.01));
  EXPECT_FALSE(cal.add(Eigen::Vector3d(10, 0, 0), Eigen::Vector3d::Zero(), 0.01));
  EXPECT_EQ(cal.calibration().samples, 0);
}

}  // namespace
}  // namespace geoposed::fusion
