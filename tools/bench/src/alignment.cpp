#include "geoposed/bench/alignment.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

namespace geoposed::bench {

std::optional<AlignmentMethod> parse_alignment_method(const std::string& name) {
  if (name == "none") return AlignmentMethod::kNone;
  if (name == "posyaw") return AlignmentMethod::kPosYaw;
  if (name == "se3") return AlignmentMethod::kSe3;
  if (name == "sim3") return AlignmentMethod::kSim3;
  return std::nullopt;
}

std::string to_string(AlignmentMethod method) {
  switch (method) {
    case AlignmentMethod::kNone:
      return "none";
    case AlignmentMethod::kPosYaw:
      return "posyaw";
    case AlignmentMethod::kSe3:
      return "se3";
    case AlignmentMethod::kSim3:
      return "sim3";
  }
  return "?";
}

double Alignment::yaw_rad() const { return std::atan2(R(1, 0), R(0, 0)); }

double Alignment::angle_rad() const { return Eigen::AngleAxisd(R).angle(); }

namespace {

Eigen::Matrix3Xd to_matrix(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = v[i];
  return m;
}

// Relative threshold below which a spread counts as zero.
constexpr double kDegenerate = 1e-9;

Alignment align_posyaw(const Eigen::Matrix3Xd& E, const Eigen::Matrix3Xd& T) {
  // Minimise sum |Rz(a) e_i + t - t_i|^2. With centred points e', t' the optimum is
  // a = atan2(sum(e'x t'y - e'y t'x), sum(e'x t'x + e'y t'y)); z does not depend on a.
  Alignment out;
  out.method = AlignmentMethod::kPosYaw;
  const Eigen::Vector3d me = E.rowwise().mean();
  const Eigen::Vector3d mt = T.rowwise().mean();
  const Eigen::Matrix3Xd Ec = E.colwise() - me;
  const Eigen::Matrix3Xd Tc = T.colwise() - mt;
  double sin_sum = 0, cos_sum = 0;
  for (Eigen::Index i = 0; i < E.cols(); ++i) {
    sin_sum += Ec(0, i) * Tc(1, i) - Ec(1, i) * Tc(0, i);
    cos_sum += Ec(0, i) * Tc(0, i) + Ec(1, i) * Tc(1, i);
  }
  const double spread = Ec.topRows<2>().squaredNorm() + Tc.topRows<2>().squaredNorm();
  double yaw = 0.0;
  if (std::hypot(sin_sum, cos_sum) <= kDegenerate * std::max(spread, 1e-300)) {
    out.degenerate = true;
  } else {
    yaw = std::atan2(sin_sum, cos_sum);
  }
  out.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  out.t = mt - out.R * me;
  return out;
}

Alignment align_umeyama(const Eigen::Matrix3Xd& E, const Eigen::Matrix3Xd& T, bool with_scale) {
  Alignment out;
  out.method = with_scale ? AlignmentMethod::kSim3 : AlignmentMethod::kSe3;
  const Eigen::Matrix4d S = Eigen::umeyama(E, T, with_scale);
  const Eigen::Matrix3d sR = S.topLeftCorner<3, 3>();
  out.scale = with_scale ? std::cbrt(sR.determinant()) : 1.0;
  out.R = sR / out.scale;
  out.t = S.topRightCorner<3, 1>();
  // The rotation is determined when the centred cross-covariance has rank >= 2
  // (Umeyama 1991, Lemma); collinear or coincident positions leave it free.
  const Eigen::Matrix3Xd Ec = E.colwise() - E.rowwise().mean();
  const Eigen::Matrix3Xd Tc = T.colwise() - T.rowwise().mean();
  const Eigen::Matrix3d C = Tc * Ec.transpose();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(C).singularValues();
  if (!(sv(1) > kDegenerate * std::max(sv(0), 1e-300))) out.degenerate = true;
  if (!std::isfinite(out.scale) || out.scale <= 0.0) {
    out.degenerate = true;
    out.scale = 1.0;
    out.R.setIdentity();
    out.t = T.rowwise().mean() - E.rowwise().mean();
  }
  return out;
}

}  // namespace

Alignment align(const std::vector<Eigen::Vector3d>& p_est,
                const std::vector<Eigen::Vector3d>& p_true, AlignmentMethod method) {
  if (p_est.size() != p_true.size())
    throw std::invalid_argument("align: position lists differ in length");
  const std::size_t n = p_est.size();
  switch (method) {
    case AlignmentMethod::kNone:
      return Alignment{};
    case AlignmentMethod::kPosYaw:
      if (n < 1) throw std::invalid_argument("align posyaw: needs at least 1 associated pose");
      return align_posyaw(to_matrix(p_est), to_matrix(p_true));
    case AlignmentMethod::kSe3:
    case AlignmentMethod::kSim3:
      if (n < 3)
        throw std::invalid_argument("align " + to_string(method) +
                                    ": needs at least 3 associated poses, got " +
                                    std::to_string(n));
      return align_umeyama(to_matrix(p_est), to_matrix(p_true), method == AlignmentMethod::kSim3);
  }
  return Alignment{};
}

void refit_rotation_from_orientations(Alignment& a, const std::vector<Eigen::Vector3d>& p_est,
                                      const std::vector<Eigen::Vector3d>& p_true,
                                      const std::vector<Eigen::Quaterniond>& q_est,
                                      const std::vector<Eigen::Quaterniond>& q_true) {
  if (!a.degenerate || a.method == AlignmentMethod::kNone) return;
  const std::size_t n = p_est.size();
  if (n == 0 || p_true.size() != n || q_est.size() != n || q_true.size() != n) return;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i)
    M += q_true[i].normalized().toRotationMatrix() *
         q_est[i].normalized().toRotationMatrix().transpose();
  Eigen::Matrix3d R;
  if (a.method == AlignmentMethod::kPosYaw) {
    // argmax trace(Rz(y)^T M): tan y = (M10 - M01) / (M00 + M11).
    const double yaw = std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1));
    R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  } else {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
    R = svd.matrixU() * D * svd.matrixV().transpose();
  }
  const Eigen::Matrix3Xd E = to_matrix(p_est);
  const Eigen::Matrix3Xd T = to_matrix(p_true);
  const Eigen::Vector3d me = E.rowwise().mean();
  const Eigen::Vector3d mt = T.rowwise().mean();
  const Eigen::Matrix3Xd Ec = E.colwise() - me;
  const Eigen::Matrix3Xd Tc = T.colwise() - mt;
  double scale = 1.0;
  if (a.method == AlignmentMethod::kSim3) {
    const double spread = Ec.squaredNorm();
    const double dot = (Tc.cwiseProduct(R * Ec)).sum();
    if (spread > 0 && dot > 0 && std::isfinite(dot / spread)) scale = dot / spread;
  }
  a.R = R;
  a.scale = scale;
  a.t = mt - scale * (R * me);
  a.rotation_from_orientations = true;
}

}  // namespace geoposed::bench
