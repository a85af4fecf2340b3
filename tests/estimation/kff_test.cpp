// kFF (eq 13) against finite differences of the kinematics.
#include <gtest/gtest.h>

#include <random>

#include "est_test_support.hpp"
#include "estimation/kff.hpp"

namespace gazestab::est {
namespace {

using test::torso_only;

TEST(Kff, EqualsFiniteDifferenceAlongTorsoVelocity) {
  std::mt19937_64 rng(7);
  for (const RobotDescription* r : {&test::robot_v1(), &test::robot_v2()}) {
    for (int k = 0; k < 50; ++k) {
      const kin::JointVector q = test::random_pose(*r, rng);
      const Eigen::Vector3d q_T_dot = Eigen::Vector3d::Random() * 0.5;  // up to ~30 deg/s
      const kin::HeadKinematicsData d = test::compute_ok(*r, q);
      FixationVelocity x_fp_dot;
      kff_velocity(d, q_T_dot, x_fp_dot);
      const test::FiniteDifference fd = test::finite_difference(*r, q, torso_only(q_T_dot));
      EXPECT_FALSE(x_fp_dot.includes_own_neck_motion);
      EXPECT_LT((x_fp_dot.v - fd.x_fp_dot).norm(), 1e-6 * (1.0 + fd.x_fp_dot.norm()));
      EXPECT_LT((x_fp_dot.w - fd.w_head).norm(), 1e-6);
      EXPECT_GT(fd.x_fp_dot.norm(), 1e-3);  // the test means something
    }
  }
}

TEST(Kff, ZeroTranslationWhenAxesParallel) {
  const RobotDescription& r = test::robot_v2();
  kin::HeadKinematicsData d;
  ASSERT_EQ(kin::compute(r, test::q_deg(10, 0, 5, 0, 0, 0, 0, 0, 0), d),
            kin::KinStatus::parallel_axes);
  FixationVelocity x_fp_dot;
  kff_velocity(d, Eigen::Vector3d(0.3, 0.1, 0.2), x_fp_dot);
  EXPECT_TRUE(x_fp_dot.all_finite());
  EXPECT_EQ(x_fp_dot.v.norm(), 0.0);
  EXPECT_GT(x_fp_dot.w.norm(), 0.1);
}

}  // namespace
}  // namespace gazestab::est
