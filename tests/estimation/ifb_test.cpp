// iFB (eq 14) against the rigid head motion, and the dead-band.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "est_test_support.hpp"
#include "estimation/ifb.hpp"

namespace gazestab::est {
namespace {

using test::neck_only;
using test::torso_only;

// The gyro reading of a head motion (finite difference of R_root_imu) rotated by iFB equals the
// head's angular velocity, and v = w x (x_fp - x_imu) is the rigid velocity of x_fp minus the
// velocity of the IMU origin (which the gyro cannot see): exact for rotation about x_imu.
TEST(Ifb, RotationAndLeverArmMatchRigidHeadMotion) {
  std::mt19937_64 rng(11);
  const RobotDescription& r = test::robot_v2();
  for (int k = 0; k < 50; ++k) {
    const kin::JointVector q = test::random_pose(r, rng);
    const kin::JointVector q_dot =
        k % 2 == 0 ? neck_only(Eigen::Vector3d::Random() * 0.5) : torso_only(Eigen::Vector3d::Random() * 0.5);
    const kin::HeadKinematicsData d = test::compute_ok(r, q);
    const test::FiniteDifference fd = test::finite_difference(r, q, q_dot);
    FixationVelocity x_fp_dot;
    ifb_velocity(d, kin::KinStatus::ok, fd.w_S, x_fp_dot);
    EXPECT_TRUE(x_fp_dot.includes_own_neck_motion);
    EXPECT_LT((x_fp_dot.w - fd.w_head).norm(), 1e-6);
    // rigid body: v(x_fp) = v(x_imu) + w x (x_fp - x_imu)
    EXPECT_LT((fd.x_imu_dot + x_fp_dot.v - fd.x_fp_dot).norm(), 1e-6);
  }
}

TEST(Ifb, ExactForRotationAboutAnAxisThroughTheImu) {
  const RobotDescription& r = test::robot_v2();
  const kin::HeadKinematicsData d = test::compute_ok(r, test::q_deg(5, -3, 8, -10, 4, 12, -5, 6, 12));
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  const double rate = 0.4;  // rad/s
  const Eigen::Vector3d w_root = rate * axis;
  FixationVelocity x_fp_dot;
  ifb_velocity(d, kin::KinStatus::ok, d.R_root_imu.transpose() * w_root, x_fp_dot);
  // x_fp rigid with the head rotating about x_imu: x(t) = x_imu + R(t) (x_fp - x_imu).
  const double h = 1e-6;
  const auto at = [&](double t) {
    return Eigen::Vector3d(d.x_imu + Eigen::AngleAxisd(rate * t, axis) * (d.x_fp - d.x_imu));
  };
  const Eigen::Vector3d v_fd = (at(h) - at(-h)) / (2 * h);
  EXPECT_LT((x_fp_dot.v - v_fd).norm(), 1e-8);
  EXPECT_GT(v_fd.norm(), 0.05);
  EXPECT_LT((x_fp_dot.w - w_root).norm(), 1e-12);
}

TEST(Ifb, DeadbandZeroesOnlyWhenEveryComponentIsSmall) {
  Eigen::Vector3d w(0.01, -0.01, 0.015);
  apply_deadband(w, 0.02);
  EXPECT_EQ(w.norm(), 0.0);
  w = Eigen::Vector3d(0.01, -0.03, 0.0);
  apply_deadband(w, 0.02);
  EXPECT_DOUBLE_EQ(w(1), -0.03);
  w = Eigen::Vector3d(0.01, 0.0, 0.0);
  apply_deadband(w, 0.0);  // off
  EXPECT_DOUBLE_EQ(w(0), 0.01);
}

}  // namespace
}  // namespace gazestab::est
