#include "geoposed/fusion/so3.hpp"

#include <gtest/gtest.h>
#include <numbers>

namespace geoposed::fusion {
namespace {

TEST(So3, ExpLogRoundTripAndMatrixAgree) {
  for (const Eigen::Vector3d& phi :
       {Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(1e-10, 0, 2e-10),
        Eigen::Vector3d(2.5, 1.0, -0.4), Eigen::Vector3d(0, 0, 3.1)}) {
    const Eigen::Quaterniond q = quat_exp(phi);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((quat_log(q) - phi).norm(), 1e-12);
    EXPECT_LT((q.toRotationMatrix() - so3_exp(phi)).norm(), 1e-12);
    const Eigen::Matrix3d ref = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((so3_exp(phi) - ref).norm(), 1e-9);
  }
}

TEST(So3, RightJacobianMatchesFiniteDifferences) {
  const Eigen::Vector3d phi(0.4, -0.9, 0.6);
  const Eigen::Matrix3d Jr = so3_right_jacobian(phi);
  const double eps = 1e-6;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(i) * eps;
    // Exp(phi + d) = Exp(phi) Exp(Jr d)  =>  Log(Exp(phi)^-1 Exp(phi + d)) / eps = Jr e_i
    const Eigen::Vector3d col = quat_log(quat_exp(phi).conjugate() * quat_exp(phi + d)) / eps;
    EXPECT_LT((col - Jr.col(i)).norm(), 1e-5);
  }
  EXPECT_LT((so3_right_jacobian_inverse(phi) * Jr - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT((so3_right_jacobian_inverse(Eigen::Vector3d(1e-7, 0, 0)) *
                 so3_right_jacobian(Eigen::Vector3d(1e-7, 0, 0)) -
             Eigen::Matrix3d::Identity())
                .norm(),
            1e-12);
}

TEST(So3, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3.5), 3.5 - 2 * std::numbers::pi, 1e-15);
  EXPECT_NEAR(wrap_angle(-3.5), -3.5 + 2 * std::numbers::pi, 1e-15);
  EXPECT_NEAR(wrap_angle(0.25), 0.25, 1e-15);
  EXPECT_NEAR(wrap_angle(7 * std::numbers::pi), std::numbers::pi, 1e-12);
}

}  // namespace
}  // namespace geoposed::fusion
