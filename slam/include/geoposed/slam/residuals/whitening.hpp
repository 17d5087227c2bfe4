#pragma once
// Whitening of Gaussian residuals: the square-root information S of a covariance Sigma,
// S^T S = Sigma^-1, so that r = S e has unit covariance and |r|^2 = e^T Sigma^-1 e.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <optional>

namespace geoposed::slam::residuals {

/// S = L^-1 where Sigma = L L^T (Cholesky). std::nullopt when Sigma is not finite, not
/// symmetric (relative 1e-9) or not positive definite.
template <int N>
std::optional<Eigen::Matrix<double, N, N>> sqrt_information(
    const Eigen::Matrix<double, N, N>& covariance) {
  if (!covariance.allFinite()) return std::nullopt;
  const double scale = covariance.cwiseAbs().maxCoeff();
  if (!(scale > 0)) return std::nullopt;
  if ((covariance - covariance.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    return std::nullopt;
  }
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(covariance);
  if (llt.info() != Eigen::Success) return std::nullopt;
  const Eigen::Matrix<double, N, N> L = llt.matrixL();
  // LLT succeeds on some semi-definite matrices (a zero pivot): demand a clearly
  // positive diagonal, relative to the largest entry.
  if (L.diagonal().minCoeff() <= 1e-12 * std::sqrt(scale)) return std::nullopt;
  Eigen::Matrix<double, N, N> S = Eigen::Matrix<double, N, N>::Identity();
  L.template triangularView<Eigen::Lower>().solveInPlace(S);
  if (!S.allFinite()) return std::nullopt;
  return S;
}

}  // namespace geoposed::slam::residuals
