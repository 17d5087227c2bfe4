#include "geoposed/fusion/gnss_position_update.hpp"

#include <algorithm>
#include <cmath>

#include "geoposed/fusion/so3.hpp"

namespace geoposed::fusion {

Eigen::Vector3d predict_antenna_position(const NominalState& x, const Eigen::Vector3d& p_BA) {
  return x.p_WB + x.q_WB * p_BA;
}

Linearization<3> linearize_gnss_position(const NominalState& x, const Eigen::Vector3d& p_BA,
                                         const GnssPositionMeasurement& z) {
  Linearization<3> lin;
  const Eigen::Matrix3d R = x.q_WB.toRotationMatrix();
  lin.r = z.p_WA - (x.p_WB + R * p_BA + x.c_gnss_U * Eigen::Vector3d::UnitZ());
  lin.H.block<3, 3>(0, ErrorIndex::kP).setIdentity();
  lin.H.block<3, 3>(0, ErrorIndex::kTheta) = -R * skew(p_BA);
  lin.H(2, ErrorIndex::kGnssBiasU) = 1.0;
  lin.R = z.cov_W;
  return lin;
}

Linearization<2> linearize_gnss_position_horizontal(const NominalState& x,
                                                    const Eigen::Vector3d& p_BA,
                                                    const GnssPositionMeasurement& z) {
  const Linearization<3> full = linearize_gnss_position(x, p_BA, z);
  Linearization<2> lin;
  lin.r = full.r.head<2>();
  lin.H = full.H.topRows<2>();
  lin.R = full.R.topLeftCorner<2, 2>();
  return lin;
}

GnssPositionMeasurement white_part(const GnssPositionMeasurement& z, std::optional<double> dt_s,
                                   const GnssErrorSplit& split) {
  GnssPositionMeasurement out = z;
  const double s_h = (split.horizontal_correlation_s > 0.0 && dt_s)
                         ? std::max(1.0, split.horizontal_correlation_s / std::max(*dt_s, 0.05))
                         : 1.0;
  const double f = std::clamp(split.vertical_bias_fraction, 0.0, 0.99);
  if (f == 0.0) {
    out.cov_W *= s_h;
    return out;
  }
  const Eigen::Vector3d d(std::sqrt(s_h), std::sqrt(s_h), std::sqrt((1.0 - f * f) * s_h));
  out.cov_W = d.asDiagonal() * z.cov_W * d.asDiagonal();
  return out;
}

double vertical_bias_sigma(const GnssPositionMeasurement& z, const GnssErrorSplit& split) {
  const double f = std::clamp(split.vertical_bias_fraction, 0.0, 0.99);
  return f * std::sqrt(std::max(z.cov_W(2, 2), 0.0));
}

void propagate_vertical_bias(FilterState& st, std::optional<double> dt_s, double sigma_m,
                             double tau_s) {
  constexpr int c = ErrorIndex::kGnssBiasU;
  if (!dt_s || !(tau_s > 0.0)) {
    st.x.c_gnss_U = 0.0;
    st.P.row(c).setZero();
    st.P.col(c).setZero();
    st.P(c, c) = sigma_m * sigma_m;
    return;
  }
  const double phi = std::exp(-std::max(*dt_s, 0.0) / tau_s);
  st.x.c_gnss_U *= phi;
  st.P.row(c) *= phi;
  st.P.col(c) *= phi;
  st.P(c, c) += sigma_m * sigma_m * (1.0 - phi * phi);
}

void seed_vertical_bias(FilterState& st, double sigma_m) {
  constexpr int c = ErrorIndex::kGnssBiasU, u = ErrorIndex::kP + 2;
  const double var = sigma_m * sigma_m;
  st.x.c_gnss_U = 0.0;
  st.P.row(c).setZero();
  st.P.col(c).setZero();
  st.P(c, c) = var;
  // The initial height variance includes the fix's (>= var): [P_uu, -var; -var, var] is PSD.
  st.P(u, u) = std::max(st.P(u, u), var);
  st.P(u, c) = st.P(c, u) = -var;
}

}  // namespace geoposed::fusion
