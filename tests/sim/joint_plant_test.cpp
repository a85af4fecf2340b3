// Joint dynamics of the simulated head: the discrete plants against the continuous models.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/joint_plant.hpp"
#include "sim_test_support.hpp"

namespace gazestab::sim {
namespace {

/// Continuous unit-step response of K / (Tw^2 s^2 + 2 zeta Tw s + 1), zeta < 1.
double second_order_step(const JointDynamics& d, double t) {
  if (t <= 0.0) return 0.0;
  const double wn = 1.0 / d.Tw_s;
  const double wd = wn * std::sqrt(1.0 - d.zeta * d.zeta);
  const double s = d.zeta * wn;
  return d.gain * (1.0 - std::exp(-s * t) * (std::cos(wd * t) + s / wd * std::sin(wd * t)));
}

std::vector<double> step_response(const JointDynamics& d, int steps) {
  VelocityPlant p(d);
  std::vector<double> y;
  for (int k = 0; k < steps; ++k) y.push_back(p.step(1.0));  // y[k] is the output at (k+1) ms
  return y;
}

TEST(SimJointPlant, ZohOfAnIntegratorIsExact) {
  Eigen::Matrix2d A;
  A << 0.0, 1.0, 0.0, 0.0;
  const Eigen::Vector2d B(0.0, 1.0);
  Eigen::Matrix2d Phi;
  Eigen::Vector2d Gamma;
  lti::zoh_discretize(A, B, 0.1, Phi, Gamma);
  EXPECT_NEAR(Phi(0, 1), 0.1, 1e-15);
  EXPECT_NEAR(Gamma(0), 0.005, 1e-15);
  EXPECT_NEAR(Gamma(1), 0.1, 1e-15);
}

TEST(SimJointPlant, NeckStepMatchesTheIdentifiedSecondOrderModel) {
  const JointDynamics& d = kNeckDynamics;
  const std::vector<double> y = step_response(d, 1000);
  // Dead time 27 ms: nothing at t <= 27 ms, motion right after.
  for (int k = 0; k < 27; ++k) EXPECT_EQ(y[static_cast<std::size_t>(k)], 0.0) << "t = " << k + 1 << " ms";
  EXPECT_GT(y[27], 0.0);
  // Exact ZOH: the samples equal the continuous response delayed by Td.
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double t = static_cast<double>(k + 1) * 1e-3 - d.dead_time_s;
    ASSERT_NEAR(y[k], second_order_step(d, t), 1e-9) << "k = " << k;
  }
  // Overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 39.2 % for zeta 0.286, final value K.
  const auto peak = std::max_element(y.begin(), y.end());
  const double overshoot = *peak / d.gain - 1.0;
  EXPECT_NEAR(overshoot, std::exp(-std::numbers::pi * d.zeta / std::sqrt(1.0 - d.zeta * d.zeta)), 2e-3);
  EXPECT_NEAR(overshoot, 0.39, 0.01);
  // Peak at Td + pi / omega_d = 27 + 52.5 ms.
  const double t_peak_ms = static_cast<double>(peak - y.begin() + 1);
  EXPECT_NEAR(t_peak_ms, 79.5, 1.0);
  EXPECT_NEAR(y.back(), 0.978, 1e-6);
}

TEST(SimJointPlant, EyesAreFasterAndBetterDamped) {
  const std::vector<double> y = step_response(kEyeDynamics, 500);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(y[static_cast<std::size_t>(k)], 0.0);
  EXPECT_GT(y[10], 0.0);
  const double overshoot = *std::max_element(y.begin(), y.end()) - 1.0;
  EXPECT_NEAR(overshoot, std::exp(-std::numbers::pi * 0.7 / std::sqrt(1.0 - 0.49)), 2e-3);  // 4.6 %
  EXPECT_NEAR(y.back(), 1.0, 1e-9);
}

TEST(SimJointPlant, TorsoIsFirstOrderWithTau50ms) {
  const std::vector<double> y = step_response(kTorsoDynamics, 400);
  EXPECT_GT(y[0], 0.0);  // no dead time
  EXPECT_NEAR(y[49], 1.0 - std::exp(-1.0), 1e-9);  // t = tau
  EXPECT_NEAR(y[149], 1.0 - std::exp(-3.0), 1e-9);
  for (std::size_t k = 1; k < y.size(); ++k) ASSERT_GE(y[k], y[k - 1]);  // no overshoot
}

TEST(SimJointPlant, PositionIntegratesVelocityAndStopsAtTheLimit) {
  const RobotDescription& r = test::robot_v2();
  SimParams p;
  p.initial_q_deg = {};
  JointPlant plant(r, p);
  JointPlant::Vector9d cmd = JointPlant::Vector9d::Zero();
  const JointPlant::Vector9d none = JointPlant::Vector9d::Zero();
  const int ny = index(Joint::neck_yaw);
  const double yaw_max = r.joint(Joint::neck_yaw).max_deg * test::kDeg;
  EXPECT_DOUBLE_EQ(plant.closest_approach()(ny), yaw_max);  // from 0, limits symmetric
  cmd(ny) = 20.0 * test::kDeg;
  for (int k = 0; k < 1000; ++k) plant.step(cmd, none);
  EXPECT_NEAR(plant.closest_approach()(ny), yaw_max - plant.q()(ny), 1e-12);
  // After 1 s at 20 deg/s: K (1 s - Td) plus the settled lag terms, about 19 deg.
  const double expected = 0.978 * 20.0 * (1.0 - 0.027 - 2.0 * 0.286 * 0.016);
  EXPECT_NEAR(plant.q()(ny) / test::kDeg, expected, 0.05);
  EXPECT_NEAR(plant.qdot()(ny) / test::kDeg, 0.978 * 20.0, 1e-6);
  for (int k = 0; k < 3000; ++k) plant.step(cmd, none);
  EXPECT_DOUBLE_EQ(plant.q()(ny), r.joint(Joint::neck_yaw).max_deg * test::kDeg);
  EXPECT_EQ(plant.qdot()(ny), 0.0);
  EXPECT_GT(plant.limit_hits()[static_cast<std::size_t>(ny)], 0U);
  EXPECT_EQ(plant.closest_approach()(ny), 0.0);
  // Other joints untouched.
  EXPECT_EQ(plant.q()(index(Joint::neck_pitch)), 0.0);
}

}  // namespace
}  // namespace gazestab::sim
