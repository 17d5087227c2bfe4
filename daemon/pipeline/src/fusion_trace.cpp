#include "geoposed/pipeline/fusion_trace.hpp"

#include <cmath>
#include <iomanip>

#include "geoposed/core/error.hpp"

namespace geoposed::pipeline {
namespace {

constexpr double kDeg = 180.0 / M_PI;

double yaw_deg(const Eigen::Quaterniond& q_WB) { return fusion::yaw_of(q_WB) * kDeg; }

double yaw_sigma_deg(const fusion::FilterState& st) {
  return std::sqrt(std::max(fusion::yaw_variance(st), 0.0)) * kDeg;
}

}  // namespace

FusionTrace::FusionTrace(const std::filesystem::path& path) : path_(path), out_(path) {
  if (!out_) throw InputError(path_, "cannot open for writing");
  out_ << "#fix_t_ns,filter_t_ns,running,aligned,filter_yaw_deg,filter_yaw_sigma_deg,"
          "gsf_started,gsf_yaw_deg,gsf_yaw_sigma_deg,gsf_max_weight,gsf_updates,gsf_yaw_rate_bias_deg_s,"
          "mag_converged,mag_samples,mag_observable_axes,mag_hard_iron_x_uT,"
          "mag_hard_iron_y_uT,mag_hard_iron_z_uT,mag_field_norm_uT,"
          "mag_headings_accepted,mag_headings_rejected,yaw_resets,b_g_z,b_a_x,b_a_y,b_a_z,"
          "p_U_m,v_U_mps,p_U_sigma_m,v_U_sigma_mps,b_a_U_mps2,b_a_U_sigma_mps2,c_U_m,c_U_sigma_m,"
          "q_WB_w,q_WB_x,q_WB_y,q_WB_z,tilt_sigma_deg\n";
  out_ << std::setprecision(10);
}

void FusionTrace::add(const GnssFix& fix, const fusion::Estimator& e) {
  const bool running = e.running();
  out_ << fix.t_ns << ',';
  if (running) {
    const fusion::FilterState& st = e.state();
    out_ << st.x.t_ns << ",1," << (e.yaw_aligned() ? 1 : 0) << ',' << yaw_deg(st.x.q_WB) << ','
         << yaw_sigma_deg(st) << ',';
  } else {
    out_ << ",0,0,,,";
  }
  const fusion::YawGsf& gsf = e.yaw_gsf();
  if (gsf.started()) {
    double w = 0;
    for (double wk : gsf.weights()) w = std::max(w, wk);
    out_ << "1," << gsf.yaw() * kDeg << ',' << gsf.yaw_sigma() * kDeg << ',' << w << ','
         << gsf.updates() << ',' << gsf.yaw_rate_bias() * kDeg << ',';
  } else {
    out_ << "0,,,,0,,";
  }
  const fusion::MagCalibration& c = e.mag_calibration();
  const fusion::EstimatorCounters& n = e.counters();
  out_ << (c.converged ? 1 : 0) << ',' << c.samples << ',' << c.observable_axes << ','
       << c.hard_iron_uT.x() << ',' << c.hard_iron_uT.y() << ',' << c.hard_iron_uT.z() << ','
       << c.field_norm_uT << ',' << n.mag_heading.accepted << ','
       << n.mag_heading.rejected_gate + n.mag_heading.rejected_precheck << ',' << n.yaw_resets;
  if (running) {
    const fusion::NominalState& x = e.state().x;
    const fusion::ErrorCovariance& P = e.state().P;
    using fusion::ErrorIndex;
    // The accelerometer bias along W up (the vertical channel's bias), and its sigma.
    const Eigen::Vector3d u_B = x.q_WB.conjugate() * Eigen::Vector3d::UnitZ();
    const double var_ba_U =
        u_B.dot(P.block<3, 3>(ErrorIndex::kBa, ErrorIndex::kBa) * u_B);
    const auto sd = [](double var) { return std::sqrt(std::max(var, 0.0)); };
    out_ << ',' << x.b_g.z() << ',' << x.b_a.x() << ',' << x.b_a.y() << ',' << x.b_a.z() << ','
         << x.p_WB.z() << ',' << x.v_WB.z() << ','
         << sd(P(ErrorIndex::kP + 2, ErrorIndex::kP + 2)) << ','
         << sd(P(ErrorIndex::kV + 2, ErrorIndex::kV + 2)) << ',' << u_B.dot(x.b_a) << ','
         << sd(var_ba_U) << ',' << x.c_gnss_U << ','
         << sd(P(ErrorIndex::kGnssBiasU, ErrorIndex::kGnssBiasU)) << ',' << x.q_WB.w() << ','
         << x.q_WB.x() << ',' << x.q_WB.y() << ',' << x.q_WB.z() << ','
         << sd(fusion::tilt_variance(e.state())) * kDeg;
  } else {
    out_ << ",,,,,,,,,,,,,,,,,";
  }
  out_ << '\n';
  ++rows_;
}

void FusionTrace::finish() {
  out_.flush();
  if (!out_) throw InputError(path_, "write failed");
}

}  // namespace geoposed::pipeline
