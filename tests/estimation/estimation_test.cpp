// Estimation: kFF (eq 13) and iFB (eq 14) against finite differences of the kinematics, the
// fused estimate, gyro bias calibration and tracking, the encoder differentiator, the facade.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "est_test_support.hpp"
#include "estimation/estimator.hpp"
#include "estimation/internal_model.hpp"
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

// --- fused ---------------------------------------------------------------------------------------

/// Reference for the internal model, computed independently: y = G(s) e^{-D s} u by RK4 at a
/// fine step on x' = A x + B u(t - D), u(t) = u_j on [j dt, (j+1) dt). D and dt are whole
/// multiples of the fine step, so the input is constant over every sub-step.
struct ReferenceJoint {
  Eigen::Matrix2d A;
  Eigen::Vector2d B;
  double delay_s, dt;
  static constexpr double kH = 1e-4;
  std::vector<Eigen::Vector3d> inputs;  ///< u_j
  Eigen::Matrix<double, 2, 3> x = Eigen::Matrix<double, 2, 3>::Zero();
  double t = 0.0;

  static ReferenceJoint second_order(double K, double Tw, double zeta, double D, double dt) {
    ReferenceJoint r{};
    const double wn = 1.0 / Tw;
    r.A << 0.0, 1.0, -wn * wn, -2.0 * zeta * wn;
    r.B << 0.0, K * wn * wn;
    r.delay_s = D;
    r.dt = dt;
    return r;
  }
  static ReferenceJoint first_order(double tau, double D, double dt) {
    ReferenceJoint r{};
    r.A << -1.0 / tau, 0.0, 0.0, -1.0;
    r.B << 1.0 / tau, 0.0;
    r.delay_s = D;
    r.dt = dt;
    return r;
  }
  Eigen::Vector3d u_at(double time) const {
    const long j = std::lround(std::floor(time / dt + 1e-9));
    if (time < 0.0 || j < 0 || j >= static_cast<long>(inputs.size())) return Eigen::Vector3d::Zero();
    return inputs[static_cast<std::size_t>(j)];
  }
  /// Velocity at time `t_end` (advances the integration).
  Eigen::Vector3d velocity_at(double t_end) {
    while (t < t_end - 0.5 * kH) {
      const Eigen::RowVector3d u = u_at(t + 0.5 * kH - delay_s).transpose();
      const auto f = [&](const Eigen::Matrix<double, 2, 3>& s) -> Eigen::Matrix<double, 2, 3> {
        return A * s + B * u;
      };
      const Eigen::Matrix<double, 2, 3> k1 = f(x), k2 = f(x + 0.5 * kH * k1),
                                        k3 = f(x + 0.5 * kH * k2), k4 = f(x + kH * k3);
      x += kH / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      t += kH;
    }
    return x.row(0).transpose();
  }
};

Eigen::Vector3d command_at(int k) {  // a step, a reversal and a ramp, different per joint
  if (k < 5) return Eigen::Vector3d::Zero();
  if (k < 25) return Eigen::Vector3d(0.3, -0.1, 0.2);
  if (k < 40) return Eigen::Vector3d(-0.2, 0.15, 0.0);
  return Eigen::Vector3d(0.01 * (k - 40), 0.0, -0.005 * (k - 40));
}

TEST(JointResponseModel, NeckMatchesTheIdentifiedPlantIncludingTheFractionalDelay) {
  for (const double dt : {0.01, 0.004, 0.001}) {
    const double D = 0.037;  // 10 ms sensing + 27 ms dead time: 3.7 cycles at 100 Hz
    JointResponseModel model = JointResponseModel::second_order(0.978, 0.016, 0.286, D);
    ReferenceJoint ref = ReferenceJoint::second_order(0.978, 0.016, 0.286, D, dt);
    double max_err = 0.0, max_y = 0.0;
    const int cycles = static_cast<int>(std::lround(0.6 / dt));
    for (int k = 0; k < cycles; ++k) {
      const Eigen::Vector3d u = command_at(static_cast<int>(k * dt / 0.01));
      ref.inputs.push_back(u);
      const Eigen::Vector3d y = model.step(u, dt);  // u starts now, at t_k = k dt
      const Eigen::Vector3d y_ref = ref.velocity_at(k * dt);
      max_err = std::max(max_err, (y - y_ref).cwiseAbs().maxCoeff());
      max_y = std::max(max_y, y_ref.cwiseAbs().maxCoeff());
      if (k * dt < 0.05 + D - 1e-9) {
        EXPECT_EQ(y.norm(), 0.0) << "nothing before the delay has passed, k " << k;
      }
    }
    EXPECT_LT(max_err, 1e-7) << "dt " << dt;
    EXPECT_GT(max_y, 0.3) << "the resonance overshoots the 0.3 rad/s step";
  }
}

TEST(JointResponseModel, StepSettlesToTheGainAndAgeShiftsTheDelay) {
  const double dt = 0.01;
  JointResponseModel fresh = JointResponseModel::second_order(0.978, 0.016, 0.286, 0.037);
  JointResponseModel aged = fresh;
  aged.set_input_age_cycles(1);
  const Eigen::Vector3d u(0.5, -0.25, 0.1);  // a step at t_0
  std::vector<Eigen::Vector3d> y_fresh, y_aged;
  for (int k = 0; k < 100; ++k) {
    y_fresh.push_back(fresh.step(u, dt));
    // The same step handed over a cycle late (the previous cycle's command, on the bus since
    // t_0) gives the same response in time: aged at k+1 == fresh at k+1.
    y_aged.push_back(aged.step(k == 0 ? Eigen::Vector3d::Zero() : u, dt));
  }
  for (std::size_t k = 1; k < y_fresh.size(); ++k) {
    EXPECT_LT((y_aged[k] - y_fresh[k]).norm(), 1e-9) << k;
  }
  EXPECT_LT((fresh.velocity() - 0.978 * u).norm(), 1e-6);  // the identified gain
  EXPECT_EQ(fresh.delay_cycles(), 3);
  EXPECT_NEAR(fresh.delay_fraction_s(), 0.007, 1e-12);
  EXPECT_EQ(aged.delay_cycles(), 2);
}

TEST(JointResponseModel, FirstOrderTorsoAndGuards) {
  const double dt = 0.01;
  JointResponseModel torso = JointResponseModel::first_order(1.0, 0.05, 0.010);
  ReferenceJoint ref = ReferenceJoint::first_order(0.05, 0.010, dt);
  double max_err = 0.0;
  for (int k = 0; k < 80; ++k) {
    const Eigen::Vector3d u = command_at(k);
    ref.inputs.push_back(u);
    max_err = std::max(max_err, (torso.step(u, dt) - ref.velocity_at(k * dt)).norm());
  }
  EXPECT_LT(max_err, 1e-7);
  // Non-finite inputs count as zero; a bad dt changes nothing.
  const Eigen::Vector3d before = torso.velocity();
  EXPECT_EQ(torso.step(Eigen::Vector3d::Zero(), 0.0), before);
  EXPECT_EQ(torso.step(Eigen::Vector3d::Zero(), std::nan("")), before);
  for (int k = 0; k < 100; ++k) torso.step(Eigen::Vector3d(std::nan(""), 0.0, 0.0), dt);
  EXPECT_TRUE(torso.velocity().allFinite());
  EXPECT_LT(torso.velocity().norm(), 1e-6);
  // The delay is clamped to the input history.
  JointResponseModel slow = JointResponseModel::second_order(1.0, 0.016, 0.3, 10.0);
  slow.step(Eigen::Vector3d::Ones(), dt);
  EXPECT_EQ(slow.delay_cycles(), JointResponseModel::kMaxInputs - 3);
  EXPECT_EQ(slow.delay_fraction_s(), 0.0);
}

/// The documented sensing latency (InternalModelParams' default), s.
const double kSensingLatency = InternalModelParams{}.sensing_latency_s;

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
      fused.update(d, kin::KinStatus::ok, c, u_prev, gyro_of(w_seen), dt, out);  // last cycle's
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
      fused.update(d, kin::KinStatus::ok, c, u_prev, gyro_of(head_rotation_at(k) + push), dt, out);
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
      fused.predict_only(d, c, u_prev, dt, out);  // IMU stale
      EXPECT_EQ(fused.residual().norm(), 0.0);
    } else if (k >= 20 && k < 25) {
      fused.advance(c, u_prev, dt);  // a cycle without estimate (e.g. bad kinematics)
      out = kff;
    } else {
      fused.update(d, kin::KinStatus::ok, c, u_prev, gyro_of(w_seen), dt, out);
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
    est.update(d, kin::KinStatus::ok, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
               gyro_of(w_ext), dt, out);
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

TEST_F(InternalModelFixture, TorsoFeedForwardIsTheModelledTorsoWhenEachActuatorActs) {
  InternalModelParams p{};
  p.residual_cutoff_hz = 0.0;
  InternalModelEstimator est(p);
  const Eigen::Vector3d c(0.35, 0.0, 0.2);
  FixationVelocity out;
  for (int k = 0; k < 100; ++k) {
    est.predict_only(d, c, Eigen::Vector3d::Zero(), dt, out);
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

TEST_F(InternalModelFixture, TorsoPivotGivesTheTranslationAPushOnTheTorsoJointsWouldGive) {
  InternalModelParams p = residual_only();
  p.residual_cutoff_hz = 0.0;
  p.disturbance_pivot = DisturbancePivot::torso;
  InternalModelEstimator est(p);
  const Eigen::Vector3d q_T_push(0.2, -0.1, 0.15);  // rad/s, unseen on the bus
  const Eigen::Vector3d w_push = d.J_TN.bottomLeftCorner<3, 3>() * q_T_push;
  FixationVelocity out;
  est.update(d, kin::KinStatus::ok, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
             gyro_of(w_push), dt, out);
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
    est.predict_only(d, Eigen::Vector3d::Zero(), u_prev, dt, out);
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
    fused.update(d, kin::KinStatus::ok, Eigen::Vector3d::Zero(), u_prev, gyro, dt, out);
    ifb_velocity(d, kin::KinStatus::ok, gyro, ifb);
    u_prev = u;
    EXPECT_LT(out.w.norm(), 1e-7) << k;
    max_ifb = std::max(max_ifb, ifb.w.norm());
  }
  EXPECT_GT(max_ifb, 0.3);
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

}  // namespace
}  // namespace gazestab::est
