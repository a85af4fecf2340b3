// The internal model behind the fused source and the own-motion modes of kFF and iFB: the
// residual, the latency compensation, the torso feed-forward and our own neck's translation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "est_test_support.hpp"
#include "estimation/ifb.hpp"
#include "estimation/internal_model.hpp"
#include "estimation/kff.hpp"
#include "internal_model_reference.hpp"

namespace gazestab::est {
namespace {

using test::ReferenceJoint;
using test::command_at;
using test::kSensingLatency;

struct InternalModelFixture : ::testing::Test {
  const RobotDescription& r = test::robot_v2();
  kin::HeadKinematicsData d = test::compute_ok(r, test::q_deg(0, 0, 0, -5, 0, 0, 0, 0, 10));
  const double dt = 0.01;
  InternalModelParams params = residual_only();
  /// The documented plant (L 5 ms, tau_T 50 ms, neck 0.978/16 ms/0.286/27 ms) without latency
  /// compensation and with eq 14's lever: w = J_Tw c + r, v = J_Tv c + r x (x_fp - x_imu).
  static InternalModelParams residual_only() {
    InternalModelParams p{};
    p.latency_compensation = false;
    p.disturbance_pivot = DisturbancePivot::imu;
    return p;
  }
  Eigen::Vector3d w_external{0.0, 0.15, -0.1};  // an external push, rad/s, root frame
  Eigen::Vector3d gyro_of(const Eigen::Vector3d& w_root) const {
    return d.R_root_imu.transpose() * w_root;
  }
  /// The head the gyro sees when the plant is exactly the model: torso commands c_k (start at
  /// t_k) through 1/(tau s + 1) e^{-L s}, neck commands u_j (start at t_j) through G_N e^{-(L+Td) s}.
  ReferenceJoint torso = reference_torso();
  ReferenceJoint neck = reference_neck();
  ReferenceJoint reference_torso() const { return ReferenceJoint::first_order(0.05, kSensingLatency, dt); }
  ReferenceJoint reference_neck() const {
    return ReferenceJoint::second_order(0.978, 0.016, 0.286, kSensingLatency + 0.027, dt);
  }
  /// Back to rest with no inputs (each cutoff of a test starts from scratch).
  void reset_plant() {
    torso = reference_torso();
    neck = reference_neck();
  }
  /// One cycle of a gyro source through the model, as the Estimator runs it: the model steps on
  /// this cycle's commands, observes the gyro and gives its estimate.
  void cycle_with_gyro(InternalModelEstimator& model, const Eigen::Vector3d& q_T_dot,
                       const Eigen::Vector3d& q_N_dot_prev, const Eigen::Vector3d& w_S,
                       FixationVelocity& out) const {
    model.step(q_T_dot, q_N_dot_prev, dt);
    model.observe(d, w_S, true, dt);
    model.estimate(d, kin::KinStatus::ok, out);
  }
  /// One cycle without a gyro sample (kFF through the model, or the IMU stale): no residual.
  void cycle_without_gyro(InternalModelEstimator& model, const Eigen::Vector3d& q_T_dot,
                          const Eigen::Vector3d& q_N_dot_prev, FixationVelocity& out) const {
    model.step(q_T_dot, q_N_dot_prev, dt);
    model.clear_residual();
    model.estimate(d, kin::KinStatus::ok, out);
  }
  Eigen::Vector3d head_rotation_at(int k) {
    return d.J_TN.bottomLeftCorner<3, 3>() * torso.velocity_at(k * dt) +
           neck_rotation(d, neck.velocity_at(k * dt));
  }
};

TEST_F(InternalModelFixture, PerfectModelAndNoExternalMotionLeaveNoResidual) {
  for (const double cutoff : {0.0, 10.0}) {
    params.residual_cutoff_hz = cutoff;
    InternalModelEstimator fused(params);
    reset_plant();
    double max_res = 0.0, max_self = 0.0;
    Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
    for (int k = 0; k < 100; ++k) {
      const Eigen::Vector3d c = 0.5 * command_at(k);          // torso commands this cycle
      const Eigen::Vector3d u = -command_at(k + 3).reverse();  // our neck commands
      torso.inputs.push_back(c);
      neck.inputs.push_back(u);
      const Eigen::Vector3d w_seen = head_rotation_at(k);
      FixationVelocity kff, out;
      kff_velocity(d, c, kff);
      cycle_with_gyro(fused, c, u_prev, gyro_of(w_seen), out);  // last cycle's
      u_prev = u;
      max_res = std::max(max_res, fused.residual().norm());
      max_self = std::max(max_self, w_seen.norm());
      EXPECT_FALSE(out.includes_own_neck_motion);
      EXPECT_LT((out.w - kff.w).norm(), 1e-6) << "self-motion anticipated, k " << k;
      EXPECT_LT((out.v - kff.v).norm(), 1e-6) << k;
    }
    EXPECT_LT(max_res, 1e-7) << "cutoff " << cutoff;
    EXPECT_GT(max_self, 0.2);  // the head really moved (torso and our neck)
  }
}

TEST_F(InternalModelFixture, AGyroSlowerThanTheLoopLeavesAPerfectModelNoResidual) {
  // A 200 Hz loop and a 100 Hz IMU: every other cycle holds the last sample while our commands
  // move the model on. Read against the model then, the held sample was a residual of up to
  // 0.06 rad/s here.
  const double h = 0.005;
  torso = ReferenceJoint::first_order(0.05, kSensingLatency, h);
  neck = ReferenceJoint::second_order(0.978, 0.016, 0.286, kSensingLatency + 0.027, h);
  InternalModelEstimator fused(params);
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_held = Eigen::Vector3d::Zero();
  double max_res = 0.0, max_self = 0.0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d c = 0.5 * command_at(k);
    const Eigen::Vector3d u = -command_at(k + 3).reverse();
    torso.inputs.push_back(c);
    neck.inputs.push_back(u);
    const bool gyro_new = k % 2 == 0;
    if (gyro_new) {
      w_held = d.J_TN.bottomLeftCorner<3, 3>() * torso.velocity_at(k * h) +
               neck_rotation(d, neck.velocity_at(k * h));
    }
    fused.step(c, u_prev, h);
    fused.observe(d, gyro_of(w_held), gyro_new, h);
    u_prev = u;
    max_res = std::max(max_res, fused.residual().norm());
    max_self = std::max(max_self, w_held.norm());
  }
  EXPECT_LT(max_res, 1e-7);
  EXPECT_GT(max_self, 0.2);
}

TEST_F(InternalModelFixture, ResidualFiltersSwitchedAtRunTimeActFromTheNextObservation) {
  // At rest a constant external rotation enters the residual through the first-order low-pass:
  // after one cycle 1 - e^{-2 pi fc dt} of it.
  InternalModelEstimator model(params);
  FixationVelocity out;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const auto first_step_share = [&](InternalModelEstimator& m) {
    m.reset();
    cycle_with_gyro(m, zero, zero, gyro_of(w_external), out);
    return m.residual()(1) / w_external(1);
  };
  EXPECT_NEAR(first_step_share(model), -std::expm1(-2 * std::numbers::pi * 10.0 * dt), 1e-12);
  model.set_residual_filters(15.0, 0.005);
  EXPECT_NEAR(first_step_share(model), -std::expm1(-2 * std::numbers::pi * 15.0 * dt), 1e-12);
  EXPECT_EQ(model.params().rate_time_constant_s, 0.005);
  model.set_residual_filters(0.0, std::nan(""));  // 0 Hz: no filter; NaN keeps the rate's
  EXPECT_NEAR(first_step_share(model), 1.0, 1e-12);
  EXPECT_EQ(model.params().rate_time_constant_s, 0.005);
}

TEST_F(InternalModelFixture, ExternalRotationAppearsInTheResidualAtOnce) {
  for (const double cutoff : {0.0, 10.0}) {
    params.residual_cutoff_hz = cutoff;
    InternalModelEstimator fused(params);
    reset_plant();
    const Eigen::Vector3d c(0.35, 0.0, 0.2);
    Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
    FixationVelocity out;
    const int k_push = 50;
    const double alpha = cutoff > 0.0 ? -std::expm1(-2.0 * std::numbers::pi * cutoff * dt) : 1.0;
    for (int k = 0; k < 60; ++k) {
      const Eigen::Vector3d u(0.1, 0.0, -0.2);
      torso.inputs.push_back(c);
      neck.inputs.push_back(u);
      const Eigen::Vector3d push = k >= k_push ? w_external : Eigen::Vector3d::Zero();
      cycle_with_gyro(fused, c, u_prev, gyro_of(head_rotation_at(k) + push), out);
      u_prev = u;
      if (k < k_push) continue;
      // Not delayed by the sensing latency: the first-order filter's response only.
      const double expected = 1.0 - std::pow(1.0 - alpha, k - k_push + 1);
      EXPECT_LT((fused.residual() - expected * w_external).norm(), 1e-6) << "cutoff " << cutoff << " k " << k;
      FixationVelocity kff;
      kff_velocity(d, c, kff);
      EXPECT_LT((out.w - (kff.w + fused.residual())).norm(), 1e-12);
      EXPECT_LT((out.v - (kff.v + fused.residual().cross(d.x_fp - d.x_imu))).norm(), 1e-12);
    }
    if (cutoff > 0.0) {
      EXPECT_GT(fused.residual().dot(w_external) / w_external.squaredNorm(), 0.95);  // 100 ms in
    }
  }
}

TEST_F(InternalModelFixture, PredictOnlyKeepsTheModelsAlignedAndGivesKff) {
  params.residual_cutoff_hz = 0.0;
  InternalModelEstimator fused(params);
  const Eigen::Vector3d c(0.2, 0.0, 0.0);
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d u(0.0, 0.05 * (k % 7), -0.1);
    torso.inputs.push_back(c);
    neck.inputs.push_back(u);
    const Eigen::Vector3d w_seen = head_rotation_at(k);
    FixationVelocity out, kff;
    kff_velocity(d, c, kff);
    if (k >= 10 && k < 20) {
      cycle_without_gyro(fused, c, u_prev, out);  // IMU stale
      EXPECT_EQ(fused.residual().norm(), 0.0);
    } else if (k >= 20 && k < 25) {
      fused.step(c, u_prev, dt);  // a cycle without estimate (e.g. bad kinematics)
      fused.clear_residual();
      out = kff;
    } else {
      cycle_with_gyro(fused, c, u_prev, gyro_of(w_seen), out);
      EXPECT_LT(fused.residual().norm(), 1e-7) << k;
    }
    EXPECT_LT((out.w - kff.w).norm(), 1e-6) << k;
    u_prev = u;
  }
}

TEST_F(InternalModelFixture, HorizonsComeFromThePlantLatencies) {
  const InternalModelParams p{};  // documented plant
  EXPECT_NEAR(p.neck_latency_s(), 0.027 + 2.0 * 0.286 * 0.016, 1e-15);  // 36.2 ms
  EXPECT_NEAR(p.eye_latency_s(), 0.010 + 2.0 * 0.7 * 0.008, 1e-15);     // 21.2 ms
  EXPECT_NEAR(p.neck_horizon_s(), 0.005 + p.neck_latency_s(), 1e-15);   // 41.2 ms
  EXPECT_NEAR(p.eye_horizon_s(), 0.005 + p.eye_latency_s(), 1e-15);     // 26.2 ms
  EXPECT_EQ(params.neck_horizon_s(), 0.0);  // latency compensation off
  EXPECT_EQ(params.eye_horizon_s(), 0.0);
}

TEST_F(InternalModelFixture, LatencyCompensationExtrapolatesAnExternalRampOverEachActuatorsHorizon) {
  InternalModelParams p{};
  p.residual_cutoff_hz = 0.0;
  p.disturbance_pivot = DisturbancePivot::imu;
  InternalModelEstimator est(p);
  const Eigen::Vector3d slope(0.5, -0.2, 0.3);  // rad/s^2: an external push accelerating
  FixationVelocity out;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d w_ext = slope * (k * dt);
    cycle_with_gyro(est, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), gyro_of(w_ext), out);
  }
  // The rate filter settled (0.6 s = 30 time constants) on the ramp's slope.
  EXPECT_LT((est.residual_rate() - slope).norm(), 1e-9);
  const Eigen::Vector3d w_now = slope * (59 * dt);
  EXPECT_LT((est.residual() - w_now).norm(), 1e-12);
  EXPECT_LT((out.w - (w_now + p.neck_horizon_s() * slope)).norm(), 1e-9);
  const Eigen::Vector3d w_eyes = w_now + p.eye_horizon_s() * slope;
  EXPECT_LT((out.v - w_eyes.cross(d.x_fp - d.x_imu)).norm(), 1e-9);
  EXPECT_TRUE(out.has_own_neck_translation);
  EXPECT_EQ(out.v_own_neck.norm(), 0.0);  // our neck was never commanded
}

TEST_F(InternalModelFixture, TheCurvatureExtrapolatesOnlyWhileItPredictsTheResidualBetter) {
  InternalModelParams p{};
  p.residual_cutoff_hz = 0.0;
  p.disturbance_pivot = DisturbancePivot::imu;
  p.residual_curvature = true;
  FixationVelocity out;
  // A smooth 1 Hz push: the parabola over the neck's 41 ms beats the line.
  InternalModelEstimator smooth(p);
  const Eigen::Vector3d amplitude(0.3, -0.2, 0.1);
  double line_error = 0.0, model_error = 0.0;
  const int n = static_cast<int>(std::lround(p.neck_horizon_s() / dt));
  const auto push = [&](int k) { return Eigen::Vector3d(amplitude * std::sin(2.0 * std::numbers::pi * k * dt)); };
  for (int k = 0; k < 400; ++k) {
    cycle_with_gyro(smooth, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), gyro_of(push(k)), out);
    if (k >= 300) {
      const Eigen::Vector3d future = push(k + n);
      model_error += (out.w - future).norm();
      line_error += (smooth.residual() + p.neck_horizon_s() * smooth.residual_rate() - future).norm();
    }
  }
  EXPECT_EQ(smooth.curvature_gain(), 1.0);
  EXPECT_LT(model_error, 0.7 * line_error);
  // A residual of sensor noise: its curvature is noise squared, and stays out.
  InternalModelEstimator noisy(p);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int k = 0; k < 400; ++k) {
    cycle_with_gyro(noisy, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                    gyro_of(Eigen::Vector3d(noise(rng), noise(rng), noise(rng))), out);
  }
  EXPECT_EQ(noisy.curvature_gain(), 0.0);
  p.residual_curvature = false;
  InternalModelEstimator off(p);
  for (int k = 0; k < 400; ++k) cycle_with_gyro(off, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), gyro_of(push(k)), out);
  EXPECT_EQ(off.curvature_gain(), 0.0);
}

TEST_F(InternalModelFixture, TorsoFeedForwardIsTheModelledTorsoWhenEachActuatorActs) {
  InternalModelParams p{};
  p.residual_cutoff_hz = 0.0;
  InternalModelEstimator est(p);
  const Eigen::Vector3d c(0.35, 0.0, 0.2);
  FixationVelocity out;
  for (int k = 0; k < 100; ++k) {
    cycle_without_gyro(est, c, Eigen::Vector3d::Zero(), out);
    const Eigen::Vector3d y_now = est.torso_now_model().velocity();
    const auto at = [&](double latency) {
      return Eigen::Vector3d(c + std::exp(-latency / p.torso_time_constant_s) * (y_now - c));
    };
    EXPECT_LT((out.w - d.J_TN.bottomLeftCorner<3, 3>() * at(p.neck_latency_s())).norm(), 1e-12) << k;
    EXPECT_LT((out.v - d.J_TN.topLeftCorner<3, 3>() * at(p.eye_latency_s())).norm(), 1e-12) << k;
    if (k == 0) {
      EXPECT_LT(out.w.norm(), (d.J_TN.bottomLeftCorner<3, 3>() * c).norm());  // not at once
    }
  }
  FixationVelocity kff;
  kff_velocity(d, c, kff);
  EXPECT_LT((out.w - kff.w).norm(), 1e-8);  // 1 s of a held command: the torso is there
}

/// The torso boards' response, finely stepped: the reference ramps to the command at `a` (0: a
/// step), the velocity follows it through 1/(tau s + 1).
struct RampingTorso {
  double a = 0.0;
  double tau = 0.05;
  double reference = 0.0;
  double velocity = 0.0;
  void advance(double command, double seconds) {
    constexpr double kStep = 1e-5;
    for (int i = 0; i < static_cast<int>(std::lround(seconds / kStep)); ++i) {
      const double gap = command - reference;
      reference = a > 0.0 ? reference + std::clamp(gap, -a * kStep, a * kStep) : command;
      velocity += (reference - velocity) * (1.0 - std::exp(-kStep / tau));
    }
  }
};

TEST_F(InternalModelFixture, TheTorsoPredictionFollowsTheRampTheCommandsCarry) {
  InternalModelParams p{};
  p.residual_cutoff_hz = 0.0;
  const double a = 18.0;  // rad/s^2: 1030 deg/s^2, three units of the torso's VELOCITY_MOVE
  const auto worst_error = [&](double ramp_told) {
    InternalModelEstimator est(p);
    RampingTorso now{a}, later{a};
    const Eigen::Matrix3d J_Tw_inv = d.J_TN.bottomLeftCorner<3, 3>().inverse();
    double worst = 0.0;
    FixationVelocity out;
    for (int k = 0; k < 60; ++k) {
      const double c = k < 10 ? 0.0 : k < 30 ? 0.35 : k < 40 ? 0.35 * (40 - k) / 10.0 : 0.0;  // start, slow down
      est.step(Eigen::Vector3d(c, 0.0, 0.0), Eigen::Vector3d::Zero(), dt, Eigen::Vector3d::Constant(ramp_told));
      est.clear_residual();
      est.estimate(d, kin::KinStatus::ok, out);
      later = now;
      later.advance(c, p.neck_latency_s());  // the command held meanwhile, as the model assumes
      worst = std::max(worst, std::abs((J_Tw_inv * out.w)(0) - later.velocity));
      now.advance(c, dt);
    }
    return worst;
  };
  const double told = worst_error(a);
  const double untold = worst_error(0.0);
  std::printf("worst torso prediction error: %.2g rad/s with the ramp, %.2g as a step\n", told, untold);
  EXPECT_LT(told, 2e-3 * 0.35);  // the ramp's cycle mean held over each cycle
  EXPECT_GT(untold, 10.0 * told);
}

TEST_F(InternalModelFixture, TorsoPivotGivesTheTranslationAPushOnTheTorsoJointsWouldGive) {
  InternalModelParams p = residual_only();
  p.residual_cutoff_hz = 0.0;
  p.disturbance_pivot = DisturbancePivot::torso;
  InternalModelEstimator est(p);
  const Eigen::Vector3d q_T_push(0.2, -0.1, 0.15);  // rad/s, unseen on the bus
  const Eigen::Vector3d w_push = d.J_TN.bottomLeftCorner<3, 3>() * q_T_push;
  FixationVelocity out;
  cycle_with_gyro(est, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), gyro_of(w_push), out);
  EXPECT_LT((out.w - w_push).norm(), 1e-12);
  EXPECT_LT((out.v - d.J_TN.topLeftCorner<3, 3>() * q_T_push).norm(), 1e-12);
  // Eq 14's lever (a rotation about the IMU) gives a different, smaller translation here.
  EXPECT_GT((out.v - w_push.cross(d.x_fp - d.x_imu)).norm(), 0.1 * out.v.norm());
}

TEST_F(InternalModelFixture, OwnNeckTranslationIsTheNeckModelledWhenTheEyesAct) {
  InternalModelParams p{};
  InternalModelEstimator est(p);
  ReferenceJoint neck_at_eyes = ReferenceJoint::second_order(
      0.978, 0.016, 0.286, std::max(p.neck_dead_time_s - p.eye_latency_s(), dt), dt);
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
  FixationVelocity out;
  double max_v = 0.0;
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d u = -command_at(k).reverse();
    neck_at_eyes.inputs.push_back(u);
    cycle_without_gyro(est, Eigen::Vector3d::Zero(), u_prev, out);
    u_prev = u;
    const Eigen::Vector3d expected = d.J_TN.topRightCorner<3, 3>() * neck_at_eyes.velocity_at(k * dt);
    EXPECT_LT((out.v_own_neck - expected).norm(), 1e-6) << k;
    max_v = std::max(max_v, expected.norm());
  }
  EXPECT_GT(max_v, 0.01);
}

TEST_F(InternalModelFixture, MeasuredOwnNeckMotionIsNotFedBackUnlikeIfb) {
  // A gyro that sees exactly our own neck (no torso, nothing external): iFB reports it, fused
  // does not: the neck law cancelling the fused estimate does not fight its own motion.
  params.residual_cutoff_hz = 0.0;
  InternalModelEstimator fused(params);
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
  double max_ifb = 0.0;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d u(0.2, -0.1, 0.3);
    torso.inputs.push_back(Eigen::Vector3d::Zero());
    neck.inputs.push_back(u);
    const Eigen::Vector3d gyro = gyro_of(head_rotation_at(k));
    FixationVelocity out, ifb;
    cycle_with_gyro(fused, Eigen::Vector3d::Zero(), u_prev, gyro, out);
    ifb_velocity(d, kin::KinStatus::ok, gyro, ifb);
    u_prev = u;
    EXPECT_LT(out.w.norm(), 1e-7) << k;
    max_ifb = std::max(max_ifb, ifb.w.norm());
  }
  EXPECT_GT(max_ifb, 0.3);
}

}  // namespace
}  // namespace gazestab::est
