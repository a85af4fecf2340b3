// Gyro bias: start-up calibration at rest and online tracking while still.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "est_test_support.hpp"
#include "estimation/ifb.hpp"

namespace gazestab::est {
namespace {

using test::kDeg;

struct BiasFixture : ::testing::Test {
  std::mt19937_64 rng{1234};
  std::normal_distribution<double> noise{0.0, 0.7 * kDeg};  // MTx at 100 Hz, per axis
  const double dt = 0.01;
  Eigen::Vector3d noisy(const Eigen::Vector3d& w) {
    return w + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
};

TEST_F(BiasFixture, CalibrationConvergesToConstantBias) {
  const Eigen::Vector3d b(0.4 * kDeg, -0.7 * kDeg, 0.25 * kDeg);
  GyroBias bias;
  BiasStatus s = BiasStatus::calibrating;
  int n = 0;
  while (s != BiasStatus::calibrated && n < 1000) {
    s = bias.calibrate(noisy(b), dt);
    ++n;
  }
  EXPECT_EQ(s, BiasStatus::calibrated);
  EXPECT_EQ(n, 300);  // no false "moving" on sensor noise
  EXPECT_LT((bias.bias() - b).norm(), 0.15 * kDeg);  // std of the mean ~0.04 deg/s per axis
}

TEST_F(BiasFixture, ReportsMovingWhileTheHeadMoves) {
  GyroBias bias;
  BiasStatus s = BiasStatus::calibrating;
  bool saw_moving = false;
  for (int k = 0; k < 1000; ++k) {  // a 10 deg/s sway
    const double t = k * dt;
    const Eigen::Vector3d w(0.0, 10.0 * kDeg * std::sin(2.0 * std::numbers::pi * 0.5 * t), 0.0);
    s = bias.calibrate(noisy(w), dt);
    saw_moving = saw_moving || s == BiasStatus::moving;
    ASSERT_NE(s, BiasStatus::calibrated) << k;
  }
  EXPECT_TRUE(saw_moving);
  // A steady turn has no spread but a magnitude no bias has.
  GyroBias steady;
  for (int k = 0; k < 300; ++k) s = steady.calibrate(noisy(Eigen::Vector3d(0, 0, 8 * kDeg)), dt);
  EXPECT_EQ(s, BiasStatus::moving);
  // Once still, a full clean window calibrates (the first few samples still see the turn in
  // the motion filter and restart the window).
  int n = 0;
  while (s != BiasStatus::calibrated && n < 1000) {
    s = steady.calibrate(noisy(Eigen::Vector3d::Zero()), dt);
    ++n;
  }
  EXPECT_EQ(s, BiasStatus::calibrated);
  EXPECT_GE(n, 300);
  EXPECT_LT(n, 330);
  EXPECT_LT(steady.bias().norm(), 0.15 * kDeg);
}

TEST_F(BiasFixture, OnlineTrackingFollowsSlowDriftWhileStillAndFreezesWhenMoving) {
  GyroBias bias;
  const Eigen::Vector3d b0(0.3 * kDeg, 0.0, -0.2 * kDeg);
  for (int k = 0; k < 300; ++k) bias.calibrate(noisy(b0), dt);
  ASSERT_EQ(bias.status(), BiasStatus::calibrated);
  // Drift of 0.005 deg/s per second on x for 200 s (1 deg/s in total).
  const Eigen::Vector3d drift_rate(0.005 * kDeg, 0.0, 0.0);
  Eigen::Vector3d b_true = b0;
  for (int k = 0; k < 20000; ++k) {
    b_true += drift_rate * dt;
    bias.track(noisy(b_true), false, dt);
  }
  // First-order lag on a ramp: rate * tau = 0.1 deg/s.
  EXPECT_LT((bias.bias() - b_true).norm(), 0.2 * kDeg);
  EXPECT_GT((b0 - b_true).norm(), 0.9 * kDeg);

  // Commanded motion freezes it, even if the signal is still.
  const Eigen::Vector3d frozen = bias.bias();
  for (int k = 0; k < 3000; ++k) EXPECT_FALSE(bias.track(noisy(b_true + Eigen::Vector3d(0.5 * kDeg, 0, 0)), true, dt));
  EXPECT_EQ(bias.bias(), frozen);
  // So does real head motion without a command (an external push).
  for (int k = 0; k < 3000; ++k) bias.track(noisy(b_true + Eigen::Vector3d(0, 15 * kDeg, 0)), false, dt);
  EXPECT_EQ(bias.bias(), frozen);
}

TEST(GyroBias, CalibrationOffMeansZeroBiasAtOnce) {
  GyroBiasParams p;
  p.calibration_samples = 0;
  GyroBias bias(p);
  EXPECT_EQ(bias.status(), BiasStatus::calibrated);
  EXPECT_EQ(bias.bias().norm(), 0.0);
}

}  // namespace
}  // namespace gazestab::est
