// The estimator the loop runs: the IMU fall-back, the own-motion modes, the encoder torso
// velocity, non-finite inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "est_test_support.hpp"
#include "estimation/estimator.hpp"
#include "estimation/kff.hpp"
#include "internal_model_reference.hpp"

namespace gazestab::est {
namespace {

using test::ReferenceJoint;
using test::command_at;
using test::kSensingLatency;

TEST(Estimator, FallsBackWhenImuStaleAndCountsChanges) {
  const RobotDescription& r = test::robot_v2();
  const kin::JointVector q = test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10);
  const kin::HeadKinematicsData d = test::compute_ok(r, q);
  EstimatorParams p;
  p.source = Source::ifb;
  p.ifb_own_motion_model = false;  // the raw gyro: out.w is the sample itself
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

TEST(Estimator, IfbOwnMotionModelTakesOurNeckOutOfTheGyroAndIgnoresTheTorsoCommands) {
  const RobotDescription& r = test::robot_v2();
  const kin::JointVector q = test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10);
  const kin::HeadKinematicsData d = test::compute_ok(r, q);
  EstimatorParams p;
  p.source = Source::ifb;
  p.bias.calibration_samples = 0;  // calibrated at once, bias 0
  p.model.latency_compensation = false;
  p.model.residual_cutoff_hz = 0.0;
  EstimatorParams raw = p;
  raw.ifb_own_motion_model = false;
  Estimator model_ifb(p), raw_ifb(raw);
  ReferenceJoint neck = ReferenceJoint::second_order(0.978, 0.016, 0.286, kSensingLatency + 0.027, 0.01);
  EstimatorInputs in;
  in.q = q;
  in.q_T_dot_commanded = Eigen::Vector3d(0.3, 0.0, 0.0);  // on the bus, but iFB has no feed-forward
  const Eigen::Vector3d w_external(0.0, 0.1, -0.05);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d u(0.2, -0.1, 0.3);
    neck.inputs.push_back(u);
    // The gyro sees our neck and an external rotation (the torso commands never moved the head).
    const Eigen::Vector3d w_head = neck_rotation(d, neck.velocity_at(k * 0.01)) + w_external;
    in.w_S = d.R_root_imu.transpose() * w_head;
    const FixationVelocity& m = model_ifb.update(d, kin::KinStatus::ok, in, 0.01);
    const FixationVelocity& g = raw_ifb.update(d, kin::KinStatus::ok, in, 0.01);
    in.q_N_dot_commanded = u;  // the boards execute it from the next cycle
    EXPECT_LT((m.w - w_external).norm(), 1e-7) << k;
    EXPECT_FALSE(m.includes_own_neck_motion);
    EXPECT_TRUE(m.has_own_neck_translation);
    EXPECT_LT((g.w - w_head).norm(), 1e-12) << k;
    EXPECT_TRUE(g.includes_own_neck_motion);
  }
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

// The internal model steps exactly once per cycle whatever the source, the IMU fall-back or the
// kinematics, and whether the source reads it: its joint models equal, bit for bit, a model
// stepped by hand once per cycle (with the torso only where the model feeds kFF forward).
TEST(Estimator, InternalModelStepsOncePerCycleWhateverTheSource) {
  const RobotDescription& r = test::robot_v2();
  const kin::JointVector q = test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10);
  const kin::HeadKinematicsData d = test::compute_ok(r, q);
  struct Case {
    Source source;
    bool kff_own_motion_model, ifb_own_motion_model;
    TorsoVelocitySource torso_velocity;
    bool model_sees_torso;
  };
  constexpr TorsoVelocitySource kCommanded = TorsoVelocitySource::commanded;
  const Case cases[] = {
      {Source::none, true, true, kCommanded, false},
      {Source::kff, true, true, kCommanded, true},
      {Source::kff, false, true, kCommanded, false},
      {Source::kff, true, true, TorsoVelocitySource::encoders, false},
      {Source::ifb, true, true, kCommanded, false},
      {Source::ifb, true, false, kCommanded, false},
      {Source::fused, true, true, kCommanded, true},
  };
  const double dt = 0.01;
  for (const Case& c : cases) {
    EstimatorParams p;
    p.source = c.source;
    p.kff_own_motion_model = c.kff_own_motion_model;
    p.ifb_own_motion_model = c.ifb_own_motion_model;
    p.torso_velocity = c.torso_velocity;
    p.bias.calibration_samples = 0;
    Estimator e(p);
    InternalModelEstimator by_hand(p.model);
    EstimatorInputs in;
    in.q = q;
    in.w_S = Eigen::Vector3d(0.01, -0.02, 0.03);
    for (int k = 0; k < 60; ++k) {
      in.q_T_dot_commanded = 0.5 * command_at(k);
      e.set_imu_stale(k >= 20 && k < 30);  // iFB and fused fall back to kFF
      const kin::KinStatus status =
          k >= 40 && k < 45 ? kin::KinStatus::non_finite_joints : kin::KinStatus::ok;
      e.update(d, status, in, dt);
      const Eigen::Vector3d torso =
          c.model_sees_torso ? in.q_T_dot_commanded : Eigen::Vector3d(Eigen::Vector3d::Zero());
      by_hand.step(torso, in.q_N_dot_commanded, dt);
      in.q_N_dot_commanded = -command_at(k + 3).reverse();  // executed from the next cycle
      EXPECT_EQ(e.model().neck_model().velocity(), by_hand.neck_model().velocity())
          << to_string(c.source) << " k " << k;
      EXPECT_EQ(e.model().torso_model().velocity(), by_hand.torso_model().velocity())
          << to_string(c.source) << " k " << k;
    }
    EXPECT_GT(e.model().neck_model().velocity().norm(), 0.1);  // the neck model really moved
  }
}

TEST(Estimator, IfbAndFusedTakeTheirOwnResidualFiltersOrTheSharedOnes) {
  EstimatorParams p;
  p.source = Source::ifb;
  p.model.residual_cutoff_hz = 10.0;
  p.model.rate_time_constant_s = 0.02;
  p.ifb_filters = {15.0, 0.005};
  p.fused_filters.cutoff_hz = 12.0;  // its rate filter: the shared one
  Estimator e(p);
  const auto filters = [&] {
    return std::pair(e.model().params().residual_cutoff_hz, e.model().params().rate_time_constant_s);
  };
  EXPECT_EQ(filters(), std::pair(15.0, 0.005));
  e.set_source(Source::fused);
  EXPECT_EQ(filters(), std::pair(12.0, 0.02));
  e.set_source(Source::kff);
  EXPECT_EQ(filters(), std::pair(10.0, 0.02));
  e.set_source(Source::ifb);
  EXPECT_EQ(filters(), std::pair(15.0, 0.005));
  e.reset();
  EXPECT_EQ(filters(), std::pair(15.0, 0.005));
}

}  // namespace
}  // namespace gazestab::est
