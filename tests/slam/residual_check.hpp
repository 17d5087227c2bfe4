#pragma once
// Test helper: a Ceres cost function's Jacobians against central finite differences,
// taken in each parameter block's tangent space (through its manifold, when it has one).

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

namespace geoposed::slam::testing {

struct JacobianCheck {
  bool evaluated = false;       ///< every evaluation returned true
  double max_abs_error = 0;     ///< max |analytic - numeric| over all entries
  double max_abs_jacobian = 0;  ///< max |analytic| (to judge the error against)
};

/// manifolds[i] == nullptr: block i is Euclidean.
inline JacobianCheck check_jacobians(const ceres::CostFunction& f,
                                     std::vector<std::vector<double>> blocks,
                                     const std::vector<const ceres::Manifold*>& manifolds,
                                     double h = 1e-6) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  JacobianCheck out;
  const int m = f.num_residuals();
  const auto& sizes = f.parameter_block_sizes();
  auto evaluate = [&](const std::vector<std::vector<double>>& x, Eigen::VectorXd& r,
                      std::vector<RowMajor>* J) {
    std::vector<const double*> ptrs;
    for (const auto& b : x) ptrs.push_back(b.data());
    r.resize(m);
    std::vector<double*> jptrs;
    if (J) {
      J->clear();
      for (int s : sizes) J->emplace_back(m, s);
      for (auto& j : *J) jptrs.push_back(j.data());
    }
    return f.Evaluate(ptrs.data(), r.data(), J ? jptrs.data() : nullptr);
  };
  Eigen::VectorXd r0;
  std::vector<RowMajor> J;
  out.evaluated = evaluate(blocks, r0, &J);
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const int ambient = sizes[b];
    const int tangent = manifolds[b] ? manifolds[b]->TangentSize() : ambient;
    RowMajor plus_jacobian = RowMajor::Identity(ambient, tangent);
    if (manifolds[b]) manifolds[b]->PlusJacobian(blocks[b].data(), plus_jacobian.data());
    const RowMajor analytic = J[b] * plus_jacobian;
    for (int t = 0; t < tangent; ++t) {
      std::vector<double> delta(tangent, 0.0);
      auto shifted = [&](double step) {
        auto x = blocks;
        delta[t] = step;
        if (manifolds[b]) {
          manifolds[b]->Plus(blocks[b].data(), delta.data(), x[b].data());
        } else {
          x[b][t] += step;
        }
        return x;
      };
      Eigen::VectorXd r_plus, r_minus;
      out.evaluated &= evaluate(shifted(h), r_plus, nullptr);
      out.evaluated &= evaluate(shifted(-h), r_minus, nullptr);
      const Eigen::VectorXd numeric = (r_plus - r_minus) / (2 * h);
      out.max_abs_error =
          std::max(out.max_abs_error, (analytic.col(t) - numeric).cwiseAbs().maxCoeff());
      out.max_abs_jacobian = std::max(out.max_abs_jacobian, analytic.col(t).cwiseAbs().maxCoeff());
    }
  }
  return out;
}

inline std::vector<double> as_block(const Eigen::Quaterniond& q) {
  return {q.x(), q.y(), q.z(), q.w()};
}
inline std::vector<double> as_block(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace geoposed::slam::testing
