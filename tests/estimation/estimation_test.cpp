// Estimation: kFF (eq 13) and iFB (eq 14) against finite differences of the kinematics, the
// fused estimate, gyro bias calibration and tracking, the encoder differentiator, the facade.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "est_test_support.hpp"
#include "estimation/estimator.hpp"
#include "estimation/fused.hpp"
#include "estimation/ifb.hpp"
#include "estimation/kff.hpp"
#include "estimation/velocity_differentiator.hpp"

namespace gazestab::est {
namespace {

using test::kDeg;

kin::JointVector torso_only(const Eigen::Vector3d& q_T_dot) {
  kin::JointVector q_dot = kin::JointVector::Zero();
  q_dot.head<3>() = q_T_dot;
  return q_dot;
}
kin::JointVector neck_only(const Eigen::Vector3d& q_N_dot) {
  kin::JointVector q_dot = kin::JointVector::Zero();
  q_dot.segment<3>(3) = q_N_dot;
  return q_dot;
}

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

// --- fused -------------------------------------------------------------------------------------

struct FusedFixture : ::testing::Test {
  const RobotDescription& r = test::robot_v2();
  kin::HeadKinematicsData d = test::compute_ok(r, test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10));
  const double dt = 0.01;
  Eigen::Vector3d q_T_dot{0.35, 0.0, 0.2};   // rad/s torso yaw and pitch
  Eigen::Vector3d w_external{0.0, 0.15, -0.1};  // an external push, rad/s, root frame
  Eigen::Vector3d gyro_of(const Eigen::Vector3d& w_root) const {
    return d.R_root_imu.transpose() * w_root;
  }
};

TEST_F(FusedFixture, RecoversExternalRotationThatKffMisses) {
  FusedEstimator fused(FusedParams{0.0});
  FixationVelocity kff, out;
  kff_velocity(d, q_T_dot, kff);
  const Eigen::Vector3d w_total = kff.w + w_external;
  fused.update(d, kin::KinStatus::ok, q_T_dot, Eigen::Vector3d::Zero(), gyro_of(w_total), dt, out);
  EXPECT_FALSE(out.includes_own_neck_motion);
  EXPECT_LT((out.w - w_total).norm(), 1e-12);
  EXPECT_LT((out.v - (kff.v + w_external.cross(d.x_fp - d.x_imu))).norm(), 1e-12);
  EXPECT_GT((kff.w - w_total).norm(), 0.15);  // kFF alone misses the push
}

TEST_F(FusedFixture, LatencyRingAlignsPredictionWithDelayedGyro) {
  const int delay = 3;
  FixationVelocity kff_step;
  kff_velocity(d, q_T_dot, kff_step);
  // The gyro sees the torso step `delay` cycles late; latency set right vs. set to zero.
  FusedEstimator aligned(FusedParams{delay * dt});
  FusedEstimator misaligned(FusedParams{0.0});
  EXPECT_EQ(aligned.delay_cycles(dt), delay);
  double max_res_aligned = 0.0, max_res_misaligned = 0.0;
  FixationVelocity out;
  for (int k = 0; k < 30; ++k) {
    const Eigen::Vector3d q_T = k >= 10 ? q_T_dot : Eigen::Vector3d::Zero();
    const Eigen::Vector3d w_seen = k >= 10 + delay ? kff_step.w : Eigen::Vector3d::Zero();
    aligned.update(d, kin::KinStatus::ok, q_T, Eigen::Vector3d::Zero(), gyro_of(w_seen), dt, out);
    max_res_aligned = std::max(max_res_aligned, aligned.residual().norm());
    if (k >= 10) {
      EXPECT_LT((out.w - kff_step.w).norm(), 1e-12) << k;  // self-motion anticipated
    }
    misaligned.update(d, kin::KinStatus::ok, q_T, Eigen::Vector3d::Zero(), gyro_of(w_seen), dt, out);
    max_res_misaligned = std::max(max_res_misaligned, misaligned.residual().norm());
  }
  EXPECT_LT(max_res_aligned, 1e-12);
  EXPECT_GT(max_res_misaligned, 0.9 * kff_step.w.norm());
}

TEST_F(FusedFixture, OwnNeckMotionIsRemovedFromTheResidual) {
  FusedEstimator fused(FusedParams{0.0});
  const Eigen::Vector3d q_N_dot(0.2, -0.1, 0.3);
  FixationVelocity kff, out, ifb;
  kff_velocity(d, q_T_dot, kff);
  const Eigen::Vector3d w_neck = neck_rotation(d, q_N_dot);
  const Eigen::Vector3d gyro = gyro_of(kff.w + w_neck + w_external);
  fused.update(d, kin::KinStatus::ok, q_T_dot, q_N_dot, gyro, dt, out);
  EXPECT_LT((out.w - (kff.w + w_external)).norm(), 1e-12);
  EXPECT_LT((fused.residual() - w_external).norm(), 1e-12);
  // iFB on the same gyro sees our neck too.
  ifb_velocity(d, kin::KinStatus::ok, gyro, ifb);
  EXPECT_GT((ifb.w - out.w).norm(), 0.3);
  EXPECT_LT((ifb.w - out.w - w_neck).norm(), 1e-12);
}

TEST(Fused, DelayIsClampedToTheRing) {
  FusedEstimator fused(FusedParams{10.0});
  EXPECT_EQ(fused.delay_cycles(0.01), FusedEstimator::kMaxDelayCycles - 1);
  EXPECT_EQ(fused.delay_cycles(0.0), 0);
  EXPECT_EQ(FusedEstimator(FusedParams{0.026}).delay_cycles(0.004), 7);  // round(6.5) = 7
}

// --- gyro bias -----------------------------------------------------------------------------------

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

// --- differentiator ----------------------------------------------------------------------------

TEST(VelocityDifferentiator, RobustToRepeatedSamplesBetweenBroadcasts) {
  // Loop at 1 ms, torso broadcast every 4 ms: three cycles out of four repeat the sample.
  VelocityDifferentiator<3> diff;
  const double dt = 0.001;
  const Eigen::Vector3d q_dot_true(0.5, -0.2, 0.0);
  Eigen::Vector3d held = Eigen::Vector3d::Zero();
  double max_error = 0.0;
  for (int k = 0; k <= 800; ++k) {
    if (k % 4 == 0) held = q_dot_true * (k * dt);
    const Eigen::Vector3d& v = diff.update(held, dt);
    if (k > 500) max_error = std::max(max_error, (v - q_dot_true).norm());
  }
  EXPECT_LT(max_error, 1e-9);  // after the start transient (tau 20 ms) the raw difference over the elapsed time is exact on a ramp
  // A naive per-cycle difference would read 0, 0, 0, 2.0 rad/s.
  // At rest the estimate decays to zero once the hold time passed.
  for (int k = 0; k < 300; ++k) diff.update(held, dt);
  EXPECT_LT(diff.q_dot().norm(), 1e-4);
}

TEST(VelocityDifferentiator, FiltersQuantizedEncoder) {
  VelocityDifferentiatorParams p;
  p.time_constant_s = 0.05;
  VelocityDifferentiator<1> diff(p);
  const double dt = 0.004, tick = 1.0 / 11.375 * kDeg;  // a coarse head encoder
  const double rate = 10 * kDeg;
  Eigen::Matrix<double, 1, 1> q;
  double max_error = 0.0;
  for (int k = 0; k < 500; ++k) {
    q(0) = std::floor(rate * k * dt / tick) * tick;
    diff.update(q, dt);
    if (k > 200) max_error = std::max(max_error, std::abs(diff.q_dot()(0) - rate));
  }
  EXPECT_LT(max_error, 0.15 * rate);
}

// --- facade ---------------------------------------------------------------------------------------

TEST(Estimator, FallsBackWhenImuStaleAndCountsChanges) {
  const RobotDescription& r = test::robot_v2();
  const kin::JointVector q = test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10);
  const kin::HeadKinematicsData d = test::compute_ok(r, q);
  EstimatorParams p;
  p.source = Source::ifb;
  p.bias.calibration_samples = 10;
  Estimator e(p);
  EstimatorInputs in;
  in.q = q;
  in.q_T_dot_commanded = Eigen::Vector3d(0.3, 0.0, 0.0);
  in.w_S = Eigen::Vector3d(0.0, 0.0, 0.2);

  // Not calibrated yet: falls back to kFF.
  FixationVelocity kff;
  kff_velocity(d, in.q_T_dot_commanded, kff);
  EXPECT_LT((e.update(d, kin::KinStatus::ok, in, 0.01).w - kff.w).norm(), 1e-12);
  EXPECT_EQ(e.status().active, Source::kff);
  EXPECT_TRUE(e.status().fallback);
  EXPECT_EQ(e.status().fallback_changes, 1u);

  for (int k = 0; k < 10; ++k) e.calibrate_bias(Eigen::Vector3d(0.001, 0.0, 0.0), 0.01);
  ASSERT_EQ(e.status().bias, BiasStatus::calibrated);
  const FixationVelocity& out = e.update(d, kin::KinStatus::ok, in, 0.01);
  EXPECT_EQ(e.status().active, Source::ifb);
  EXPECT_TRUE(out.includes_own_neck_motion);
  EXPECT_LT((out.w - d.R_root_imu * (in.w_S - Eigen::Vector3d(0.001, 0, 0))).norm(), 1e-9);
  EXPECT_EQ(e.status().fallback_changes, 2u);

  e.set_imu_stale(true);
  e.update(d, kin::KinStatus::ok, in, 0.01);
  e.update(d, kin::KinStatus::ok, in, 0.01);
  EXPECT_EQ(e.status().active, Source::kff);
  EXPECT_EQ(e.status().fallback_changes, 3u);  // reported once, not every cycle

  EstimatorParams pz = p;
  pz.imu_fallback = ImuFallback::zero;
  Estimator z(pz);
  z.set_imu_stale(true);
  EXPECT_EQ(z.update(d, kin::KinStatus::ok, in, 0.01).v.norm(), 0.0);
  EXPECT_EQ(z.status().active, Source::none);
}

TEST(Estimator, KffFromDifferentiatedEncoders) {
  const RobotDescription& r = test::robot_v2();
  EstimatorParams p;
  p.source = Source::kff;
  p.torso_velocity = TorsoVelocitySource::encoders;
  Estimator e(p);
  const Eigen::Vector3d q_T_dot(0.2, 0.0, -0.1);
  kin::JointVector q = test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10);
  EstimatorInputs in;
  const double dt = 0.002;
  kin::HeadKinematicsData d;
  for (int k = 0; k <= 500; ++k) {
    if (k % 2 == 0) in.q.head<3>() = q.head<3>() + q_T_dot * (k * dt);  // 4 ms broadcasts
    in.q.tail<6>() = q.tail<6>();
    ASSERT_EQ(kin::compute(r, in.q, d), kin::KinStatus::ok);
    e.update(d, kin::KinStatus::ok, in, dt);
  }
  EXPECT_LT((e.q_T_dot() - q_T_dot).norm(), 1e-9);
  FixationVelocity kff;
  kff_velocity(d, q_T_dot, kff);
  EXPECT_LT((e.x_fp_dot().v - kff.v).norm(), 1e-9);
}

TEST(Estimator, NonFiniteInputsGiveZeroOrFallback) {
  const RobotDescription& r = test::robot_v2();
  const kin::HeadKinematicsData d = test::compute_ok(r, test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10));
  EstimatorParams p;
  p.source = Source::ifb;
  p.bias.calibration_samples = 0;
  p.imu_fallback = ImuFallback::zero;
  Estimator e(p);
  EstimatorInputs in;
  in.w_S = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_TRUE(e.update(d, kin::KinStatus::ok, in, 0.01).all_finite());
  EXPECT_EQ(e.status().active, Source::none);
  p.source = Source::kff;
  Estimator k(p);
  in.q_T_dot_commanded = Eigen::Vector3d(std::nan(""), 0, 0);
  EXPECT_EQ(k.update(d, kin::KinStatus::ok, in, 0.01).w.norm(), 0.0);
}

}  // namespace
}  // namespace gazestab::est
