#include "geoposed/fusion/imu_propagator.hpp"

#include "geoposed/fusion/so3.hpp"

namespace geoposed::fusion {

namespace {
constexpr int kP = ErrorIndex::kP, kT = ErrorIndex::kTheta, kV = ErrorIndex::kV,
              kG = ErrorIndex::kBg, kA = ErrorIndex::kBa;
constexpr int kExtra = kErrorDim - ErrorIndex::kCore;  ///< states after the IMU core
}  // namespace

ImuSample interpolate(const ImuSample& s0, const ImuSample& s1, TimestampNs t) {
  ImuSample s;
  s.t_ns = t;
  const double alpha = static_cast<double>(t - s0.t_ns) / static_cast<double>(s1.t_ns - s0.t_ns);
  s.w_B = s0.w_B + alpha * (s1.w_B - s0.w_B);
  s.a_B = s0.a_B + alpha * (s1.a_B - s0.a_B);
  return s;
}

// Non-trivial blocks of Phi (the others are I, dt I or 0) and the closed-form Qd terms.
struct ImuPropagator::Blocks {
  double dt = 0.0;
  Eigen::Matrix3d p_t, p_g, p_a, t_t, t_g, v_t, v_g, v_a;
  double q_pp = 0, q_pv = 0, q_vv = 0, q_tt = 0, q_tg = 0, q_gg = 0, q_aa = 0;
  Eigen::Matrix3d q_pa, q_va;
};

ImuPropagator::ImuPropagator(const ImuNoiseDensities& noise, double gravity_mps2)
    : noise_(noise), g_W_(0.0, 0.0, -gravity_mps2) {}

void ImuPropagator::step(NominalState& x, const ImuSample& s0, const ImuSample& s1,
                         Blocks* b) const {
  const double dt = to_seconds(s1.t_ns - s0.t_ns);
  const Eigen::Vector3d w_hat = 0.5 * (s0.w_B + s1.w_B) - x.b_g;
  const Eigen::Vector3d a0 = s0.a_B - x.b_a;
  const Eigen::Vector3d a1 = s1.a_B - x.b_a;
  const Eigen::Vector3d phi = w_hat * dt;
  const Eigen::Quaterniond dq = quat_exp(phi);
  const Eigen::Matrix3d R0 = x.q_WB.toRotationMatrix();
  const Eigen::Quaterniond q1 = (x.q_WB * dq).normalized();
  const Eigen::Matrix3d R1 = q1.toRotationMatrix();
  const Eigen::Vector3d f0 = R0 * a0, f1 = R1 * a1;  // specific force in W
  const Eigen::Vector3d acc0 = f0 + g_W_, acc1 = f1 + g_W_;

  if (b != nullptr) {
    const double dt2 = dt * dt;
    const Eigen::Matrix3d dR = dq.toRotationMatrix();
    const Eigen::Matrix3d Jr = so3_right_jacobian(phi);
    const Eigen::Matrix3d F0 = skew(f0) * R0;           // R0 [a0]x
    const Eigen::Matrix3d F1 = R1 * skew(a1);           // R1 [a1]x
    const Eigen::Matrix3d F1dRt = F1 * dR.transpose();  // R1 [a1]x dR^T
    const Eigen::Matrix3d F1Jr = F1 * Jr;
    b->dt = dt;
    b->t_t = dR.transpose();
    b->t_g = -dt * Jr;
    b->v_t = -0.5 * dt * (F0 + F1dRt);
    b->v_g = 0.5 * dt2 * F1Jr;
    b->v_a = -0.5 * dt * (R0 + R1);
    b->p_t = -(dt2 / 6.0) * (2.0 * F0 + F1dRt);
    b->p_g = (dt2 * dt / 6.0) * F1Jr;
    b->p_a = -(dt2 / 6.0) * (2.0 * R0 + R1);

    const double sa2 = noise_.accel_noise * noise_.accel_noise;
    const double sg2 = noise_.gyro_noise * noise_.gyro_noise;
    const double sbg2 = noise_.gyro_random_walk * noise_.gyro_random_walk;
    const double sba2 = noise_.accel_random_walk * noise_.accel_random_walk;
    const double dt3 = dt2 * dt, dt4 = dt3 * dt, dt5 = dt4 * dt;
    b->q_tt = sg2 * dt + sbg2 * dt3 / 3.0;
    b->q_tg = -sbg2 * dt2 / 2.0;
    b->q_gg = sbg2 * dt;
    b->q_vv = sa2 * dt + sba2 * dt3 / 3.0;
    b->q_aa = sba2 * dt;
    b->q_pp = sa2 * dt3 / 3.0 + sba2 * dt5 / 20.0;
    b->q_pv = sa2 * dt2 / 2.0 + sba2 * dt4 / 8.0;
    b->q_va = -(sba2 * dt2 / 2.0) * R0;
    b->q_pa = -(sba2 * dt3 / 6.0) * R0;
  }

  x.p_WB += x.v_WB * dt + (dt * dt / 6.0) * (2.0 * acc0 + acc1);
  x.v_WB += 0.5 * dt * (acc0 + acc1);
  x.q_WB = q1;
  x.t_ns = s1.t_ns;
}

void ImuPropagator::propagate_nominal(NominalState& x, const ImuSample& s0,
                                      const ImuSample& s1) const {
  step(x, s0, s1, nullptr);
}

void ImuPropagator::propagate(NominalState& x, ErrorCovariance& P, const ImuSample& s0,
                              const ImuSample& s1) const {
  Blocks b;
  step(x, s0, s1, &b);
  using Rows = Eigen::Matrix<double, 3, kErrorDim>;
  using Cols = Eigen::Matrix<double, kErrorDim, 3>;
  // A = Phi P, row block by row block (rows g and a are unchanged).
  ErrorCovariance A;
  {
    const auto Pp = P.middleRows<3>(kP), Pt = P.middleRows<3>(kT), Pv = P.middleRows<3>(kV),
               Pg = P.middleRows<3>(kG), Pa = P.middleRows<3>(kA);
    Rows r;
    r.noalias() = Pp + b.dt * Pv;
    r.noalias() += b.p_t * Pt;
    r.noalias() += b.p_g * Pg;
    r.noalias() += b.p_a * Pa;
    A.middleRows<3>(kP) = r;
    r.noalias() = b.t_t * Pt;
    r.noalias() += b.t_g * Pg;
    A.middleRows<3>(kT) = r;
    r = Pv;
    r.noalias() += b.v_t * Pt;
    r.noalias() += b.v_g * Pg;
    r.noalias() += b.v_a * Pa;
    A.middleRows<3>(kV) = r;
    A.middleRows<3>(kG) = Pg;
    A.middleRows<3>(kA) = Pa;
    // Extra states (the GNSS vertical error) do not depend on the IMU: Phi = I there.
    // (Their own Gauss-Markov decay is applied where they are used: estimator.cpp.)
    A.bottomRows<kExtra>() = P.bottomRows<kExtra>();
  }
  // P = A Phi^T, column block by column block.
  {
    const auto Ap = A.middleCols<3>(kP), At = A.middleCols<3>(kT), Av = A.middleCols<3>(kV),
               Ag = A.middleCols<3>(kG), Aa = A.middleCols<3>(kA);
    Cols c;
    c.noalias() = Ap + b.dt * Av;
    c.noalias() += At * b.p_t.transpose();
    c.noalias() += Ag * b.p_g.transpose();
    c.noalias() += Aa * b.p_a.transpose();
    P.middleCols<3>(kP) = c;
    c.noalias() = At * b.t_t.transpose();
    c.noalias() += Ag * b.t_g.transpose();
    P.middleCols<3>(kT) = c;
    c = Av;
    c.noalias() += At * b.v_t.transpose();
    c.noalias() += Ag * b.v_g.transpose();
    c.noalias() += Aa * b.v_a.transpose();
    P.middleCols<3>(kV) = c;
    P.middleCols<3>(kG) = Ag;
    P.middleCols<3>(kA) = Aa;
    P.rightCols<kExtra>() = A.rightCols<kExtra>();
  }
  // + Qd.
  P.block<3, 3>(kP, kP).diagonal().array() += b.q_pp;
  P.block<3, 3>(kP, kV).diagonal().array() += b.q_pv;
  P.block<3, 3>(kV, kP).diagonal().array() += b.q_pv;
  P.block<3, 3>(kV, kV).diagonal().array() += b.q_vv;
  P.block<3, 3>(kT, kT).diagonal().array() += b.q_tt;
  P.block<3, 3>(kT, kG).diagonal().array() += b.q_tg;
  P.block<3, 3>(kG, kT).diagonal().array() += b.q_tg;
  P.block<3, 3>(kG, kG).diagonal().array() += b.q_gg;
  P.block<3, 3>(kA, kA).diagonal().array() += b.q_aa;
  P.block<3, 3>(kP, kA) += b.q_pa;
  P.block<3, 3>(kA, kP) += b.q_pa.transpose();
  P.block<3, 3>(kV, kA) += b.q_va;
  P.block<3, 3>(kA, kV) += b.q_va.transpose();
  symmetrize(P);
}

void ImuPropagator::transition(const NominalState& x_in, const ImuSample& s0, const ImuSample& s1,
                               ErrorCovariance& Phi, ErrorCovariance& Qd) const {
  NominalState x = x_in;
  Blocks b;
  step(x, s0, s1, &b);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Phi.setIdentity();
  Phi.block<3, 3>(kP, kT) = b.p_t;
  Phi.block<3, 3>(kP, kV) = b.dt * I;
  Phi.block<3, 3>(kP, kG) = b.p_g;
  Phi.block<3, 3>(kP, kA) = b.p_a;
  Phi.block<3, 3>(kT, kT) = b.t_t;
  Phi.block<3, 3>(kT, kG) = b.t_g;
  Phi.block<3, 3>(kV, kT) = b.v_t;
  Phi.block<3, 3>(kV, kG) = b.v_g;
  Phi.block<3, 3>(kV, kA) = b.v_a;
  Qd.setZero();
  Qd.block<3, 3>(kP, kP) = b.q_pp * I;
  Qd.block<3, 3>(kP, kV) = b.q_pv * I;
  Qd.block<3, 3>(kV, kP) = b.q_pv * I;
  Qd.block<3, 3>(kV, kV) = b.q_vv * I;
  Qd.block<3, 3>(kT, kT) = b.q_tt * I;
  Qd.block<3, 3>(kT, kG) = b.q_tg * I;
  Qd.block<3, 3>(kG, kT) = b.q_tg * I;
  Qd.block<3, 3>(kG, kG) = b.q_gg * I;
  Qd.block<3, 3>(kA, kA) = b.q_aa * I;
  Qd.block<3, 3>(kP, kA) = b.q_pa;
  Qd.block<3, 3>(kA, kP) = b.q_pa.transpose();
  Qd.block<3, 3>(kV, kA) = b.q_va;
  Qd.block<3, 3>(kA, kV) = b.q_va.transpose();
}

}  // namespace geoposed::fusion
