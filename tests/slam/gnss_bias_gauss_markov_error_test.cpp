// GnssBiasGaussMarkovError: zero on the process's mean path, whitened by
// (1 - phi^2) Sigma_b, its discretisation keeps the stationary variance, Jacobians vs
// central differences.

#include "geoposed/slam/residuals/gnss_bias_gauss_markov_error.hpp"

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "geoposed/slam/residuals/whitening.hpp"
#include "residual_check.hpp"

namespace geoposed::slam::residuals {
namespace {

using testing::as_block;

Eigen::Matrix3d stationary_covariance() {  // horizontal 1.5 m, vertical 2.5 m, correlated
  Eigen::Matrix3d cov;
  cov << 2.25, 0.3, 0.1, 0.3, 2.25, -0.2, 0.1, -0.2, 6.25;
  return cov;
}

TEST(GnssBiasGaussMarkovError, ZeroOnTheMeanPathAndWhitenedByTheStepCovariance) {
  const double phi = std::exp(-1.0 / 40.0);
  const Eigen::Matrix3d cov = (1 - phi * phi) * stationary_covariance();
  const Eigen::Matrix3d S = *sqrt_information<3>(cov);
  const GnssBiasGaussMarkovError error(phi, S);
  const Eigen::Vector3d b_a(1.0, -2.0, 3.0);
  Eigen::Vector3d b_b = phi * b_a;
  Eigen::Vector3d r;
  ASSERT_TRUE(error(b_a.data(), b_b.data(), r.data()));
  EXPECT_LT(r.norm(), 1e-12);
  const Eigen::Vector3d w(0.05, -0.1, 0.2);
  b_b += w;
  ASSERT_TRUE(error(b_a.data(), b_b.data(), r.data()));
  EXPECT_NEAR(r.squaredNorm(), w.dot(cov.inverse() * w), 1e-9);
  // Diagonal case in sigmas.
  const Eigen::Vector3d sigma(0.2, 0.3, 0.5);
  const GnssBiasGaussMarkovError diagonal(
      phi, *sqrt_information<3>(sigma.cwiseAbs2().asDiagonal().toDenseMatrix()));
  ASSERT_TRUE(diagonal(b_a.data(), b_b.data(), r.data()));
  EXPECT_LT((r - w.cwiseQuotient(sigma)).norm(), 1e-9);
}

TEST(GnssBiasGaussMarkovError, DiscretisationKeepsTheStationaryVariance) {
  // Sampling the process with the factor's own model, b_b = phi b_a + w, w ~ N(0, (1 -
  // phi^2) s^2), from the stationary distribution keeps it there for any step: the
  // model of the factor is the continuous process, not a random walk.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01;
  const double s = 1.5, tau = 60.0;
  for (const double dt : {0.2, 1.0, 30.0}) {
    const double phi = std::exp(-dt / tau);
    double sum2 = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const double b_a = s * n01(rng);
      const double b_b = phi * b_a + s * std::sqrt(1 - phi * phi) * n01(rng);
      sum2 += b_b * b_b;
    }
    EXPECT_NEAR(std::sqrt(sum2 / n), s, 0.03 * s) << "dt " << dt;
  }
}

TEST(GnssBiasGaussMarkovError, JacobiansMatchCentralDifferences) {
  const double phi = std::exp(-2.5 / 40.0);
  std::unique_ptr<ceres::CostFunction> f(GnssBiasGaussMarkovError::create(
      phi, *sqrt_information<3>(((1 - phi * phi) * stationary_covariance()).eval())));
  ASSERT_EQ(f->num_residuals(), 3);
  ASSERT_EQ(f->parameter_block_sizes(), (std::vector<int>{3, 3}));
  const auto check = testing::check_jacobians(
      *f, {as_block(Eigen::Vector3d(0.3, -1.0, 2.0)), as_block(Eigen::Vector3d(0.4, -0.7, 1.5))},
      {nullptr, nullptr});
  ASSERT_TRUE(check.evaluated);
  EXPECT_GT(check.max_abs_jacobian, 1.0);
  EXPECT_LT(check.max_abs_error, 1e-6 * check.max_abs_jacobian);
}

}  // namespace
}  // namespace geoposed::slam::residuals
