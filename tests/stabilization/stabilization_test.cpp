// Stabilization: the laws cancel the predicted fixation-point motion, decoupled vs full, DLS,
// limits, the integral neck law, the position hold, invalid inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <cstdio>
#include <algorithm>
#include <random>
#include <vector>

#include "estimation/est_test_support.hpp"
#include "estimation/ifb.hpp"
#include "estimation/kff.hpp"
#include "stabilization/dls.hpp"
#include "stabilization/laws.hpp"
#include "stabilization/limits.hpp"
#include "stabilization/stabilizer.hpp"

namespace gazestab::stab {
namespace {

using test::kDeg;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// x_fp_dot of the whole chain, J_TNE [q_T_dot; q_N_dot; q_E_dot].
Vector6d total_motion(const kin::HeadKinematicsData& d, const Eigen::Vector3d& q_T_dot,
                      const Eigen::Vector3d& q_N_dot, const Eigen::Vector3d& q_E_dot) {
  kin::Matrix6x9d J_TNE;
  kin::assemble_J_TNE(d, J_TNE);
  kin::JointVector q_dot;
  q_dot << q_T_dot, q_N_dot, q_E_dot;
  return J_TNE * q_dot;
}

/// Limits wide enough not to act.
StabilizerParams unlimited(Law law) {
  StabilizerParams p;
  p.law = law;
  p.position_gain = 0.0;
  p.limits.neck_max_velocity.setConstant(1e3);
  p.limits.eye_max_velocity.setConstant(1e3);
  p.limits.neck_max_acceleration.setConstant(1e9);
  p.limits.eye_max_acceleration.setConstant(1e9);
  p.limits.stop = {0.0, 0.0};
  p.limits.vergence_min = 0.0;
  return p;
}

TEST(Laws, CompensationCancelsTheKffDisturbance) {
  std::mt19937_64 rng(3);
  const DlsParams dls;
  double worst_dec_v = 0, worst_dec_w_neck = 0, worst_full = 0, worst_eyes_v = 0;
  double max_eye_rotation_left = 0, max_rel_neck = 0, max_rel_eyes = 0, min_sigma_full = 1e9,
         min_sigma_E = 1e9, min_sigma_N = 1e9;
  std::vector<double> sigmas;
  int damped = 0;
  for (const RobotDescription* r : {&test::robot_v1(), &test::robot_v2()}) {
    for (int k = 0; k < 200; ++k) {
      const kin::JointVector q = test::random_pose(*r, rng, 5.0, 5.0);
      const kin::HeadKinematicsData d = test::compute_ok(*r, q);
      const Eigen::Vector3d q_T_dot = Eigen::Vector3d::Random() * 20 * kDeg;
      est::FixationVelocity x_fp_dot;
      est::kff_velocity(d, q_T_dot, x_fp_dot);
      const double scale = x_fp_dot.v.norm() + x_fp_dot.w.norm();

      Eigen::Vector3d qN_dec, qE_dec, qN_full, qE_full, qN_eyes, qE_eyes;
      const DlsResult dec = decoupled_law(d, {}, x_fp_dot, dls, qN_dec, qE_dec);
      const DlsResult full = full_law(d, {}, x_fp_dot, dls, qN_full, qE_full);
      const DlsResult eyes = eye_law(d, {}, x_fp_dot.v, x_fp_dot.w, dls, qE_eyes);
      qN_eyes.setZero();
      ASSERT_EQ(dec.lambda, 0.0);
      sigmas.push_back(full.sigma_min);
      if (full.lambda > 0.0) { ++damped; continue; }
      min_sigma_full = std::min(min_sigma_full, full.sigma_min);
      min_sigma_E = std::min(min_sigma_E, eyes.sigma_min);
      Eigen::Vector3d dummy;
      min_sigma_N = std::min(min_sigma_N, neck_law(d, x_fp_dot.w, dls, dummy).sigma_min);

      // Decoupled: v cancelled exactly (eyes also take the neck's own translation); the neck
      // cancels w; what is left of w is the eyes' own rotation J_E_w q_E_dot.
      const Vector6d res_dec = total_motion(d, q_T_dot, qN_dec, qE_dec);
      worst_dec_v = std::max(worst_dec_v, res_dec.head<3>().norm() / scale);
      const Eigen::Vector3d w_left = res_dec.tail<3>() - d.J_E_w * qE_dec;
      worst_dec_w_neck = std::max(worst_dec_w_neck, w_left.norm() / scale);
      max_eye_rotation_left = std::max(max_eye_rotation_left, (d.J_E_w * qE_dec).norm() / x_fp_dot.w.norm());
      // Full: all six components.
      worst_full = std::max(worst_full, total_motion(d, q_T_dot, qN_full, qE_full).norm() / scale);
      // Eyes only: v.
      worst_eyes_v = std::max(worst_eyes_v, total_motion(d, q_T_dot, qN_eyes, qE_eyes).head<3>().norm() / scale);

      max_rel_neck = std::max(max_rel_neck, (qN_dec - qN_full).norm() / qN_full.norm());
      max_rel_eyes = std::max(max_rel_eyes, (qE_dec - qE_full).norm() / (qE_full.norm() + qN_full.norm()));
    }
  }
  std::printf("residual/|x_fp_dot|: decoupled v %.2e, decoupled w (neck) %.2e, full %.2e, eyes-only v %.2e\n",
              worst_dec_v, worst_dec_w_neck, worst_full, worst_eyes_v);
  std::printf("decoupled leaves |J_E_w q_E|/|w| up to %.3f; |dqN|/|qN| %.3f, |dqE|/|q| %.3f\n",
              max_eye_rotation_left, max_rel_neck, max_rel_eyes);
  std::sort(sigmas.begin(), sigmas.end());
  std::printf("J_NE sigma_min quantiles 1%% %.4f 5%% %.4f 50%% %.4f; damped %d/400\n", sigmas[4], sigmas[20], sigmas[200], damped);
  std::printf("sigma_min: J_NE %.4f, J_E %.4f, J_Nw %.4f\n", min_sigma_full, min_sigma_E, min_sigma_N);
  EXPECT_LT(worst_dec_v, 1e-12);
  EXPECT_LT(worst_dec_w_neck, 1e-12);
  EXPECT_LT(worst_full, 1e-10);
  EXPECT_LT(worst_eyes_v, 1e-12);
}

// The laws agree where the neck's compensation leaves x_fp almost still (torso yaw: neck yaw is
// nearly coaxial), so the eyes, and with them the eye-rotation rows the full law also cancels,
// hardly move. Measured (v2, deg/s, torso at 20 deg/s): central pose yaw: identical; tilted
// pose yaw: neck 19.70 vs 20.54 (4 %). For torso roll the full law instead cancels the rotation
// of the cyclopean eye frame too and asks for ~-97 deg/s neck yaw against ~-97 version.
TEST(Laws, DecoupledAndFullAgreeOnTorsoYaw) {
  // Undamped here (sigma_min(J_NE) 0.031 at the central pose): the exact eq 15. The default
  // damping (0.1) deliberately gives up this equality for the counter-rotation direction.
  DlsParams dls;
  dls.sigma_threshold = 0.02;
  dls.lambda_max = 0.02;
  const Eigen::Vector3d q_T_dot(20 * kDeg, 0, 0);
  {
    const kin::HeadKinematicsData d = test::compute_ok(test::robot_v2(), test::q_deg(0, 0, 0, 0, 0, 0, 0, 0, 10));
    est::FixationVelocity x;
    est::kff_velocity(d, q_T_dot, x);
    Eigen::Vector3d qN_d, qE_d, qN_f, qE_f;
    decoupled_law(d, {}, x, dls, qN_d, qE_d);
    EXPECT_EQ(full_law(d, {}, x, dls, qN_f, qE_f).lambda, 0.0);
    EXPECT_LT((qN_d - qN_f).norm(), 1e-9);
    EXPECT_LT((qE_d - qE_f).norm(), 1e-9);
    EXPECT_NEAR(qN_d(2), 20 * kDeg, 1e-9);  // neck yaw follows torso yaw (same sign convention)
  }
  {
    const kin::HeadKinematicsData d = test::compute_ok(test::robot_v2(), test::q_deg(0, 0, 0, -10, 0, 0, -5, 5, 15));
    est::FixationVelocity x;
    est::kff_velocity(d, q_T_dot, x);
    Eigen::Vector3d qN_d, qE_d, qN_f, qE_f;
    decoupled_law(d, {}, x, dls, qN_d, qE_d);
    full_law(d, {}, x, dls, qN_f, qE_f);
    EXPECT_LT((qN_d - qN_f).norm(), 0.08 * qN_f.norm());
    EXPECT_LT((qE_d - qE_f).norm(), 0.08 * qN_f.norm());
  }
}

TEST(Laws, IfbEyesUseVDirectlyKffEyesAddNeckTranslation) {
  const kin::HeadKinematicsData d = test::compute_ok(test::robot_v2(), test::q_deg(0, 0, 0, -10, 0, 0, -5, 5, 15));
  est::FixationVelocity x;
  est::kff_velocity(d, Eigen::Vector3d(0, 0, 20 * kDeg), x);  // torso pitch
  const DlsParams dls;
  Eigen::Vector3d qN, qE_kff, qE_ifb, qE_v;
  decoupled_law(d, {}, x, dls, qN, qE_kff);
  x.includes_own_neck_motion = true;
  decoupled_law(d, {}, x, dls, qN, qE_ifb);
  eye_law(d, {}, x.v, x.w, dls, qE_v);
  EXPECT_LT((qE_ifb - qE_v).norm(), 1e-15);
  EXPECT_GT((qE_kff - qE_ifb).norm(), 5 * kDeg);
  // With iFB the gyro sees total head motion: an estimate of (disturbance + our neck) gives
  // the same eye command as kFF's disturbance-plus-neck-translation.
  est::FixationVelocity total = x;
  total.v += neck_translation(d, qN);
  decoupled_law(d, {}, total, dls, qN, qE_ifb);
  EXPECT_LT((qE_ifb - qE_kff).norm(), 1e-12);
}

/// The point at `depth` on the line from the eyes' midpoint through x_fp.
Eigen::Vector3d point_at_depth(const kin::HeadKinematicsData& d, double depth) {
  const Eigen::Vector3d o_c = 0.5 * (d.o_left + d.o_right);
  return o_c + depth * (d.x_fp - o_c).normalized();
}

/// Speed across the gaze of the point at `depth` when every joint moves by q_dot (central
/// differences of the kinematics), m/s.
double speed_across_gaze(const RobotDescription& r, const kin::JointVector& q,
                         const kin::JointVector& q_dot, double depth) {
  const double h = 1e-6;
  const kin::HeadKinematicsData c = test::compute_ok(r, q);
  const Eigen::Vector3d v = (point_at_depth(test::compute_ok(r, q + h * q_dot), depth) -
                             point_at_depth(test::compute_ok(r, q - h * q_dot), depth)) / (2 * h);
  const Eigen::Vector3d u = (point_at_depth(c, 1.0) - 0.5 * (c.o_left + c.o_right)).normalized();
  return (v - u * u.dot(v)).norm();
}

TEST(StabilizationDepth, EveryLawKeepsThePointAtTheDepthStillAcrossTheGaze) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> torso_rate(-0.35, 0.35);  // up to 20 deg/s per joint
  const DlsParams dls{1e-6, 1e-6};                                 // undamped: exact solves
  double worst_ratio = 0.0;
  double paper_speed_sum = 0.0;
  int cases = 0;
  for (const RobotDescription* r : {&test::robot_v1(), &test::robot_v2()}) {
    for (int k = 0; k < 40; ++k) {
      const kin::JointVector q = test::random_pose(*r, rng, 10.0, 5.0);
      const kin::HeadKinematicsData d = test::compute_ok(*r, q);
      const double D = (d.x_fp - 0.5 * (d.o_left + d.o_right)).norm();
      const Eigen::Vector3d q_T_dot(torso_rate(rng), torso_rate(rng), torso_rate(rng));
      est::FixationVelocity x;
      est::kff_velocity(d, q_T_dot, x);
      for (const double depth : {0.5 * D, D + 0.16, 3.0 * D}) {
        const StabilizationPoint point = stabilization_point(d, depth);
        ASSERT_FALSE(point.at_fixation_point());
        ASSERT_LT((point.x_s(d.x_fp) - point_at_depth(d, depth)).norm(), 1e-12);
        for (const Law law : {Law::decoupled, Law::full, Law::eyes_only}) {
          Eigen::Vector3d qN = Eigen::Vector3d::Zero(), qE, qN_paper = Eigen::Vector3d::Zero(), qE_paper;
          if (law == Law::decoupled) {
            decoupled_law(d, point, x, dls, qN, qE);
            decoupled_law(d, {}, x, dls, qN_paper, qE_paper);
          } else if (law == Law::full) {
            full_law(d, point, x, dls, qN, qE);
            full_law(d, {}, x, dls, qN_paper, qE_paper);
          } else {
            eye_law(d, point, x.v, x.w, dls, qE);
            eye_law(d, {}, x.v, x.w, dls, qE_paper);
          }
          kin::JointVector q_dot, q_dot_paper;
          q_dot << q_T_dot, qN, qE;
          q_dot_paper << q_T_dot, qN_paper, qE_paper;
          const double paper = speed_across_gaze(*r, q, q_dot_paper, depth);
          const double ours = speed_across_gaze(*r, q, q_dot, depth);
          paper_speed_sum += paper;
          worst_ratio = std::max(worst_ratio, ours / paper);
          ++cases;
        }
      }
    }
  }
  const double paper_mean = paper_speed_sum / cases;
  std::printf("%d cases: the point at the depth moves across the gaze at most %.2g of the paper "
              "law's speed there (its mean %.3g m/s)\n", cases, worst_ratio, paper_mean);
  EXPECT_GT(paper_mean, 5e-3);  // the paper's objective does leave it moving
  EXPECT_LT(worst_ratio, 1e-3);
}

TEST(StabilizationDepth, AtTheFixationPointOrWithoutADepthItIsThePapersObjective) {
  const kin::HeadKinematicsData d = test::compute_ok(test::robot_v2(), test::q_deg(5, -3, 8, -10, 4, 6, -5, 5, 12));
  const double D = (d.x_fp - 0.5 * (d.o_left + d.o_right)).norm();
  for (const double depth : {0.0, -1.0, D, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_TRUE(stabilization_point(d, depth).at_fixation_point()) << depth;
  }
  const StabilizationPoint near = stabilization_point(d, D + 1e-9);
  EXPECT_FALSE(near.at_fixation_point());
  EXPECT_NEAR(near.scale, 1.0, 1e-8);
}

TEST(Dls, ExactAboveThresholdBoundedAtSingularity) {
  const DlsParams p{0.05, 0.05};
  Eigen::Matrix3d J;
  J << 1, 0.2, 0, 0, 0.5, 0.1, 0.3, 0, 0.8;
  const Eigen::Vector3d b(0.3, -0.2, 0.5);
  Eigen::Vector3d x;
  DlsResult r = dls_solve<3>(J, b, p, x);
  EXPECT_EQ(r.lambda, 0.0);
  EXPECT_LT((J * x - b).norm(), 1e-12);

  J.col(2).setZero();  // exactly singular
  r = dls_solve<3>(J, b, p, x);
  EXPECT_NEAR(r.sigma_min, 0.0, 1e-12);
  EXPECT_NEAR(r.lambda, 0.05, 1e-12);
  EXPECT_TRUE(x.allFinite());
  EXPECT_LE(x.norm(), b.norm() / (2 * 0.05) + 1e-12);
  // Nearly singular: still bounded, damping ramps in continuously.
  J(2, 2) = 1e-9;
  r = dls_solve<3>(J, b, p, x);
  EXPECT_LE(x.norm(), b.norm() / (2 * 0.05) + 1e-9);
  J(2, 2) = 1e-12 + 0.0;
  Eigen::Matrix<double, 6, 6> J6 = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b6 = Eigen::Matrix<double, 6, 1>::Ones(), x6;
  dls_solve<6>(J6, b6, p, x6);
  EXPECT_EQ(x6.norm(), 0.0);
  J6(0, 0) = std::nan("");
  dls_solve<6>(J6, b6, p, x6);
  EXPECT_EQ(x6.norm(), 0.0);
}

/// dls_solve<3> as it was before its finiteness checks were taken from sums: every component
/// checked, J^-1 checked element by element (the reference for the shortcut).
DlsResult dls_solve_elementwise(const Eigen::Matrix3d& J, const Eigen::Vector3d& b,
                                const DlsParams& params, Eigen::Vector3d& x) {
  x.setZero();
  if (!J.allFinite() || !b.allFinite()) return {};
  Eigen::Matrix3d J_inv;
  bool invertible = false;
  J.computeInverseWithCheck(J_inv, invertible, 0.0);
  const double threshold = std::max(params.sigma_threshold, 0.0);
  if (invertible && J_inv.allFinite() && !(J_inv.squaredNorm() * threshold * threshold > 1.0)) {
    x = J_inv * b;
    return {std::numeric_limits<double>::quiet_NaN(), 0.0};
  }
  Eigen::Vector3d x_svd;
  const DlsResult r = dls_solve<3>(J, b, params, x_svd);  // J singular or near: the SVD's
  x = x_svd;
  return r;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(Dls, TheFinitenessShortcutsGiveTheElementwiseChecksResults) {
  // Random, ill-conditioned (near-singular: a column nearly the sum of the others, at the
  // threshold and below), overflowing and non-finite J and b, each component in turn.
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int undamped = 0, damped = 0, zero = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    Eigen::Matrix3d J;
    Eigen::Vector3d b;
    for (int i = 0; i < 9; ++i) J(i) = uniform(rng);
    for (int i = 0; i < 3; ++i) b(i) = uniform(rng);
    const int kind = trial % 8;
    if (kind == 1 || kind == 2) {  // sigma_min near and far below the threshold
      const double eps = kind == 1 ? 0.1 * uniform(rng) : 1e-9 * uniform(rng);
      J.col(2) = J.col(0) + J.col(1) + eps * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
    }
    if (kind == 3) J.col(1) = J.col(0);  // exactly singular
    if (kind == 4) J *= 1e154 * (1.0 + uniform(rng));  // J^-1 tiny, the sums may overflow
    if (kind == 5) J.row(trial % 3) *= 1e-160;  // J^-1's squared norm overflows
    if (kind == 6) {  // one to three non-finite components, where the trial puts them
      const double bad[] = {inf, -inf, nan};
      for (int k = 0; k <= (trial / 8) % 3; ++k) J((trial / 24 + 4 * k) % 9) = bad[(trial / 8 + k) % 3];
    }
    if (kind == 7) b(trial % 3) = trial % 2 ? nan : inf;
    if (trial % 5 == 0) b *= 1e308;  // b's sum overflows
    for (const DlsParams params : {DlsParams{}, DlsParams{0.0, 0.1}, DlsParams{0.5, 0.2}}) {
      Eigen::Vector3d x, x_ref;
      const DlsResult r = dls_solve<3>(J, b, params, x, SigmaMin::skipped);
      const DlsResult r_ref = dls_solve_elementwise(J, b, params, x_ref);
      for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(same_bits(x(i), x_ref(i))) << trial << " " << i << ": " << x(i) << " " << x_ref(i);
      }
      ASSERT_TRUE(same_bits(r.lambda, r_ref.lambda)) << trial;
      ASSERT_TRUE(same_bits(r.sigma_min, r_ref.sigma_min) || (std::isnan(r.sigma_min) && std::isnan(r_ref.sigma_min))) << trial;
      if (x.isZero(0.0)) {
        ++zero;
      } else if (r.lambda == 0.0) {
        ++undamped;
      } else {
        ++damped;
      }
    }
  }
  // Every path taken.
  EXPECT_GT(undamped, 1000);
  EXPECT_GT(damped, 500);
  EXPECT_GT(zero, 500);
}

TEST(Dls, FullLawBoundedAtSingularPose) {
  // Force J_NE singular: a duplicated column (neck yaw equal to version column).
  kin::HeadKinematicsData d = test::compute_ok(test::robot_v2(), test::q_deg(0, 0, 0, 0, 0, 0, 0, 0, 10));
  d.J_E.col(1) = d.J_TN.block<3, 1>(0, 5);
  d.J_E_w.col(1) = d.J_TN.block<3, 1>(3, 5);
  est::FixationVelocity x;
  x.v << 0.05, -0.02, 0.01;
  x.w << 0.1, 0.2, -0.3;
  const DlsParams dls;
  Eigen::Vector3d qN, qE;
  const DlsResult r = full_law(d, {}, x, dls, qN, qE);
  EXPECT_LT(r.sigma_min, 1e-9);
  EXPECT_GT(r.lambda, 0.0);
  Vector6d q;
  q << qN, qE;
  Vector6d b;
  b << x.v, x.w;
  EXPECT_LE(q.norm(), b.norm() / (2 * dls.lambda_max) + 1e-9);
}

// --- limits --------------------------------------------------------------------------------------

TEST(Limits, VelocitySaturationScalesTheWholeVector) {
  Eigen::Vector3d q_dot(2.0, -0.5, 0.1);
  const Eigen::Vector3d max(1.0, 1.0, 1.0);
  EXPECT_TRUE(saturate_velocity(q_dot, max));
  EXPECT_NEAR(q_dot(0), 1.0, 1e-15);
  EXPECT_NEAR(q_dot(1), -0.25, 1e-15);  // direction kept
  EXPECT_NEAR(q_dot(2), 0.05, 1e-15);
  Eigen::Vector3d small(0.5, 0.2, -0.9);
  EXPECT_FALSE(saturate_velocity(small, max));
  EXPECT_EQ(small, Eigen::Vector3d(0.5, 0.2, -0.9));
}

TEST(Limits, AccelerationSaturation) {
  const Eigen::Vector3d a_max(10.0, 10.0, 20.0);
  const double dt = 0.01;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  const Eigen::Vector3d target(1.0, -0.5, 1.0);
  int cycles = 0;
  while ((prev - target).norm() > 1e-12 && cycles < 1000) {
    Eigen::Vector3d q_dot = target;
    saturate_acceleration(q_dot, prev, a_max, dt);
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(q_dot(i) - prev(i)), a_max(i) * dt + 1e-12);
    prev = q_dot;
    ++cycles;
  }
  EXPECT_EQ(cycles, 10);  // 1 rad/s at 10 rad/s^2 = 0.1 s
}

TEST(Limits, StoppingSpeedCoversTheRoomExactly) {
  for (const double a : {5.0, 17.45}) {
    for (const double latency : {0.0, 0.05}) {
      for (const double room : {1e-4, 0.01, 0.3}) {
        const double v = stopping_speed(room, a, latency);
        EXPECT_NEAR(v * latency + v * v / (2 * a), room, 1e-12 * room) << a << " " << latency << " " << room;
      }
    }
  }
  EXPECT_NEAR(stopping_speed(0.02, 10.0, 0.0), std::sqrt(2 * 10.0 * 0.02), 1e-15);
  EXPECT_EQ(stopping_speed(0.0, 10.0, 0.05), 0.0);
  EXPECT_EQ(stopping_speed(-0.1, 10.0, 0.05), 0.0);
}

TEST(Limits, SlowdownNearPositionLimits) {
  const Eigen::Vector3d q_min(-1, -1, -1), q_max(1, 1, 1), a(10, 10, 10);
  const StopParams stop{0.05, 0.01};
  const double cap = stopping_speed(0.04, 10.0, 0.05);  // room 0.04 to the margin
  // joint 0 0.05 below the upper limit moving up; joint 1 0.05 above the lower moving down;
  // joint 2 as close to the upper but moving away (down) -> untouched.
  Eigen::Vector3d q(0.95, -0.95, 0.95);
  Eigen::Vector3d q_dot(0.8, -0.8, -0.8);
  ASSERT_LT(cap, 0.8);
  EXPECT_TRUE(slow_near_limits(q_dot, q, q_min, q_max, a, stop, 1.0));
  EXPECT_NEAR(q_dot(0), cap, 1e-15);
  EXPECT_NEAR(q_dot(1), -cap, 1e-15);
  EXPECT_EQ(q_dot(2), -0.8);
  // Slower than the cap: untouched; a joint reaching twice its command gets half the cap.
  q_dot << 0.5 * cap, -0.4, 0.0;
  EXPECT_FALSE(slow_near_limits(q_dot, Eigen::Vector3d(0.95, 0.0, 0.95), q_min, q_max, a, stop, 1.0));
  EXPECT_EQ(q_dot, Eigen::Vector3d(0.5 * cap, -0.4, 0.0));
  q_dot << 0.8, -0.8, 0.0;
  EXPECT_TRUE(slow_near_limits(q_dot, q, q_min, q_max, a, stop, 2.0));
  EXPECT_NEAR(q_dot(0), 0.5 * cap, 1e-15);
  // At the margin and beyond the limit: zero toward it.
  q_dot << 0.4, -0.4, 0.4;
  q << 0.99, -1.2, 0.5;
  slow_near_limits(q_dot, q, q_min, q_max, a, stop, 1.0);
  EXPECT_EQ(q_dot(0), 0.0);
  EXPECT_EQ(q_dot(1), 0.0);
  EXPECT_EQ(q_dot(2), 0.4);
}

/// Closest approach to q_max of one joint driven toward it at 0.6 rad/s for 2 s, rad: 10 ms
/// cycles commanding from the position at the cycle, acceleration-limited, slowed near the limit
/// with `stop`; the joint follows its command `delay_s` late (1 ms steps).
double closest_approach(double q_max, double a, double delay_s, const StopParams& stop) {
  constexpr double kCycle = 0.01, kStep = 0.001;
  const int delay_steps = static_cast<int>(std::lround(delay_s / kStep));
  std::vector<double> in_flight(static_cast<std::size_t>(delay_steps), 0.0);
  const Eigen::Vector3d lo = Eigen::Vector3d::Constant(-q_max), hi = Eigen::Vector3d::Constant(q_max);
  const Eigen::Vector3d accel = Eigen::Vector3d::Constant(a);
  Eigen::Vector3d q = Eigen::Vector3d::Zero(), command = Eigen::Vector3d::Zero();
  double closest = q_max;
  for (int step = 0; step < 2000; ++step) {
    if (step % 10 == 0) {
      const Eigen::Vector3d prev = command;
      command.setConstant(0.6);
      saturate_acceleration(command, prev, accel, kCycle);
      slow_near_limits(command, q, lo, hi, accel, stop, 1.0);
    }
    in_flight.push_back(command(0));
    q(0) += in_flight.front() * kStep;
    in_flight.erase(in_flight.begin());
    closest = std::min(closest, q_max - q(0));
  }
  return closest;
}

TEST(Limits, AJointThatReactsWithinTheLatencyStopsAtTheMarginAndGetsItsRange) {
  const double q_max = 20 * kDeg, a = 1000 * kDeg, margin = 0.25 * kDeg;
  // The joint responds 35 ms late, the command holds for a 10 ms cycle: about 40 ms, and the
  // cap's latency is e times that (limits.hpp).
  const double closest = closest_approach(q_max, a, 0.035, StopParams{0.12, margin});
  EXPECT_GE(closest, margin - 1e-9);
  EXPECT_LE(closest, margin + 0.01 * kDeg);  // the whole range up to the margin
  // The joint's own latency alone is not enough: it passes the margin, and the limit.
  EXPECT_LT(closest_approach(q_max, a, 0.035, StopParams{0.045, margin}), 0.0);
}

TEST(Limits, VergenceFloor) {
  const double min = 2 * kDeg, dt = 0.01;
  double v = -1.0;
  EXPECT_TRUE(vergence_floor(v, 2.5 * kDeg, min, dt));
  EXPECT_NEAR(2.5 * kDeg + v * dt, min, 1e-15);  // stops exactly at the floor
  v = -1.0;
  vergence_floor(v, 2.0 * kDeg, min, dt);
  EXPECT_EQ(v, 0.0);
  v = -1.0;
  vergence_floor(v, 1.0 * kDeg, min, dt);  // already below: no further decrease
  EXPECT_EQ(v, 0.0);
  v = 0.5;
  EXPECT_FALSE(vergence_floor(v, 1.0 * kDeg, min, dt));  // increasing is fine
  EXPECT_EQ(v, 0.5);
  v = -0.001;
  EXPECT_FALSE(vergence_floor(v, 10 * kDeg, min, dt));
}

// --- stabilizer ----------------------------------------------------------------------------------

struct StabilizerFixture : ::testing::Test {
  const RobotDescription& r = test::robot_v2();
  kin::JointVector q = test::q_deg(0, 0, 0, -10, 0, 0, -5, 5, 15);
  kin::HeadKinematicsData d = test::compute_ok(r, q);
  const double dt = 0.01;
  est::FixationVelocity kff(const Eigen::Vector3d& q_T_dot) const {
    est::FixationVelocity x;
    est::kff_velocity(d, q_T_dot, x);
    return x;
  }
};

TEST_F(StabilizerFixture, MatchesTheLawWhenNothingLimits) {
  for (Law law : {Law::decoupled, Law::full, Law::eyes_only}) {
    Stabilizer s(r, unlimited(law));
    const est::FixationVelocity x = kff(Eigen::Vector3d(0.2, 0.1, -0.15));
    StabilizerCommand c;
    EXPECT_EQ(s.update(d, kin::KinStatus::ok, q, x, dt, c), StabStatus::ok);
    EXPECT_EQ(c.limited, 0);
    Eigen::Vector3d qN = Eigen::Vector3d::Zero(), qE;
    if (law == Law::decoupled) decoupled_law(d, {}, x, DlsParams{}, qN, qE);
    if (law == Law::full) full_law(d, {}, x, DlsParams{}, qN, qE);
    if (law == Law::eyes_only) eye_law(d, {}, x.v, x.w, DlsParams{}, qE);
    EXPECT_LT((c.q_N_dot - qN).norm(), 1e-12) << to_string(law);
    EXPECT_LT((c.q_E_dot - qE).norm(), 1e-12) << to_string(law);
    if (law == Law::eyes_only) {
      EXPECT_EQ(c.q_N_dot.norm(), 0.0);
    }
  }
}

TEST_F(StabilizerFixture, CommandsAreDividedByTheJointsGainsAndLimitedAfterwards) {
  Stabilizer unit(r, unlimited(Law::decoupled));
  Stabilizer weak(r, unlimited(Law::decoupled));
  est::FixationVelocity x = kff(Eigen::Vector3d(0.2, 0.1, -0.15));
  StabilizerCommand c1, c2;
  unit.update(d, kin::KinStatus::ok, q, x, dt, c1);
  x.neck_gain = 0.8;  // the neck reaches 80 % of its command (not driven harder), the eyes 125 %
  x.eye_gain = 1.25;
  weak.update(d, kin::KinStatus::ok, q, x, dt, c2);
  EXPECT_LT((c2.q_N_dot - c1.q_N_dot).norm(), 1e-12);
  EXPECT_LT((c2.q_E_dot - c1.q_E_dot / 1.25).norm(), 1e-12);
  // A gain no joint can have is ignored, and the limits still hold after the division.
  x.neck_gain = 0.0;
  x.eye_gain = std::nan("");
  Stabilizer odd(r, unlimited(Law::decoupled));
  odd.update(d, kin::KinStatus::ok, q, x, dt, c2);
  EXPECT_LT((c2.q_N_dot - c1.q_N_dot).norm(), 1e-12);
  EXPECT_LT((c2.q_E_dot - c1.q_E_dot).norm(), 1e-12);
  StabilizerParams p = unlimited(Law::decoupled);
  x.neck_gain = 1.25;
  x.eye_gain = 1.0;
  p.limits.neck_max_velocity.setConstant(0.5 * c1.q_N_dot.cwiseAbs().maxCoeff());
  Stabilizer tight(r, p);
  tight.update(d, kin::KinStatus::ok, q, x, dt, c2);
  EXPECT_LE(c2.q_N_dot.cwiseAbs().maxCoeff(), p.limits.neck_max_velocity(0) + 1e-12);
  EXPECT_TRUE(c2.limited & kNeckVelocity);
}

TEST_F(StabilizerFixture, LimitsHoldInTheStabilizer) {
  StabilizerParams p;
  p.position_gain = 0.0;
  Stabilizer s(r, p);
  // A violent disturbance: 200 deg/s torso.
  const est::FixationVelocity x = kff(Eigen::Vector3d(200, 80, -150) * kDeg);
  StabilizerCommand c;
  Eigen::Vector3d prev_N = Eigen::Vector3d::Zero(), prev_E = Eigen::Vector3d::Zero();
  for (int k = 0; k < 100; ++k) {
    s.update(d, kin::KinStatus::ok, q, x, dt, c);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::abs(c.q_N_dot(i)), p.limits.neck_max_velocity(i) + 1e-12);
      EXPECT_LE(std::abs(c.q_E_dot(i)), p.limits.eye_max_velocity(i) + 1e-12);
      EXPECT_LE(std::abs(c.q_N_dot(i) - prev_N(i)), p.limits.neck_max_acceleration(i) * dt + 1e-12);
      EXPECT_LE(std::abs(c.q_E_dot(i) - prev_E(i)), p.limits.eye_max_acceleration(i) * dt + 1e-12);
    }
    prev_N = c.q_N_dot;
    prev_E = c.q_E_dot;
  }
  EXPECT_TRUE(c.limited & kNeckVelocity);
  EXPECT_GT(c.q_N_dot.cwiseAbs().maxCoeff(), 0.99 * p.limits.neck_max_velocity(0));
  s.reset();  // stop: the acceleration limit restarts from zero
  s.update(d, kin::KinStatus::ok, q, x, dt, c);
  EXPECT_LE(c.q_N_dot.cwiseAbs().maxCoeff(), p.limits.neck_max_acceleration(0) * dt + 1e-12);
}

TEST_F(StabilizerFixture, NearLimitAndVergenceFloorInTheStabilizer) {
  StabilizerParams p = unlimited(Law::eyes_only);
  p.limits.stop = {0.0, 0.0};  // isolate the floor from the slowdown near vergence's min
  p.limits.vergence_min = 2 * kDeg;
  Stabilizer s(r, p);
  // Vergence at 2.2 deg and a disturbance that asks to reduce it (fixation point moving away).
  kin::JointVector qv = test::q_deg(0, 0, 0, -10, 0, 0, -5, 5, 2.2);
  const kin::HeadKinematicsData dv = test::compute_ok(r, qv);
  est::FixationVelocity x;
  x.v = dv.J_E.col(2) * (0.5);  // the law answers with vergence -0.5 rad/s
  StabilizerCommand c;
  s.update(dv, kin::KinStatus::ok, qv, x, dt, c);
  EXPECT_TRUE(c.limited & kVergenceFloor);
  EXPECT_NEAR(qv(8) + c.q_E_dot(2) * dt, 2 * kDeg, 1e-12);
  // Eye tilt 1 deg from its upper limit, pushed up: capped at the speed from which it stops at
  // the margin, reacting after the latency and decelerating at its acceleration limit; the cap
  // divided by the eyes' gain when they reach more than their command.
  const double tilt_max = r.joint(Joint::eyes_tilt).max_deg * kDeg;
  kin::JointVector qt = q;
  qt(6) = tilt_max - 1 * kDeg;
  const kin::HeadKinematicsData dt_ = test::compute_ok(r, qt);
  x.v = -dt_.J_E.col(0) * 0.3;  // the law answers tilt +0.3 rad/s
  p.limits.stop = {0.06, 0.25 * kDeg};
  p.limits.eye_max_acceleration.setConstant(3000 * kDeg);
  for (const double gain : {1.0, 1.5}) {
    x.eye_gain = gain;
    Stabilizer s2(r, p);
    s2.update(dt_, kin::KinStatus::ok, qt, x, dt, c);
    EXPECT_TRUE(c.limited & kEyePosition);
    const double v = c.q_E_dot(0) * gain;  // what the joint reaches
    EXPECT_NEAR(v * 0.06 + v * v / (2 * 3000 * kDeg), 0.75 * kDeg, 1e-12);
  }
}

TEST_F(StabilizerFixture, InvalidInputsGiveZeros) {
  Stabilizer s(r, StabilizerParams{});
  StabilizerCommand c;
  est::FixationVelocity x = kff(Eigen::Vector3d(0.2, 0.0, 0.0));
  x.v(1) = std::nan("");
  EXPECT_EQ(s.update(d, kin::KinStatus::ok, q, x, dt, c), StabStatus::non_finite_estimate);
  EXPECT_EQ(c.q_N_dot.norm() + c.q_E_dot.norm(), 0.0);
  x = kff(Eigen::Vector3d(0.2, 0.0, 0.0));
  EXPECT_EQ(s.update(d, kin::KinStatus::ok, q, x, std::nan(""), c), StabStatus::non_finite_estimate);
  EXPECT_EQ(c.q_N_dot.norm() + c.q_E_dot.norm(), 0.0);
  kin::JointVector q_nan = q;
  q_nan(3) = std::numeric_limits<double>::infinity();
  kin::HeadKinematicsData d_nan;
  ASSERT_EQ(kin::compute(r, q_nan, d_nan), kin::KinStatus::non_finite_joints);
  EXPECT_EQ(s.update(d_nan, kin::KinStatus::non_finite_joints, q_nan, x, dt, c), StabStatus::invalid_kinematics);
  EXPECT_EQ(c.q_N_dot.norm() + c.q_E_dot.norm(), 0.0);
  // Parallel optical axes: eyes zero, the neck still cancels the rotation.
  kin::JointVector q_par = test::q_deg(0, 0, 0, -10, 0, 0, -5, 5, 0);
  kin::HeadKinematicsData d_par;
  ASSERT_EQ(kin::compute(r, q_par, d_par), kin::KinStatus::parallel_axes);
  est::FixationVelocity x_par;
  est::kff_velocity(d_par, Eigen::Vector3d(0.2, 0, 0), x_par);
  for (Law law : {Law::decoupled, Law::full}) {
    Stabilizer sp(r, unlimited(law));
    EXPECT_EQ(sp.update(d_par, kin::KinStatus::parallel_axes, q_par, x_par, dt, c), StabStatus::eyes_singular);
    EXPECT_EQ(c.q_E_dot.norm(), 0.0);
    EXPECT_TRUE(c.q_N_dot.allFinite());
    EXPECT_LT((d_par.J_TN.bottomRightCorner<3, 3>() * c.q_N_dot + x_par.w).norm(), 1e-12);
  }
  // A Jacobian full of NaN would give NaN commands: caught, zero.
  kin::HeadKinematicsData d_bad = d;
  d_bad.J_TN(3, 3) = std::nan("");
  d_bad.J_E(0, 0) = std::nan("");
  x = kff(Eigen::Vector3d(0.2, 0.0, 0.0));
  const StabStatus st = s.update(d_bad, kin::KinStatus::ok, q, x, dt, c);
  EXPECT_TRUE(c.q_N_dot.allFinite() && c.q_E_dot.allFinite()) << to_string(st);
}

TEST_F(StabilizerFixture, IntegralNeckLawOnFeedbackOnly) {
  StabilizerParams p = unlimited(Law::decoupled);
  p.integral_neck = true;
  p.integral_gain = 11.0;
  p.integral_limit = 10 * kDeg;
  Stabilizer s(r, p);
  est::FixationVelocity x;  // iFB-like: the head turning at 0.2 rad/s about z
  x.w << 0.0, 0.0, 0.2;
  x.includes_own_neck_motion = true;
  StabilizerCommand c;
  s.update(d, kin::KinStatus::ok, q, x, dt, c);
  EXPECT_NEAR(s.integral()(2), 0.2 * dt, 1e-15);
  Eigen::Vector3d qN_expected;
  neck_law(d, Eigen::Vector3d(0, 0, 11.0 * 0.2 * dt), DlsParams{}, qN_expected);
  EXPECT_LT((c.q_N_dot - qN_expected).norm(), 1e-12);
  for (int k = 0; k < 200; ++k) s.update(d, kin::KinStatus::ok, q, x, dt, c);
  EXPECT_NEAR(s.integral()(2), 10 * kDeg, 1e-15);  // anti-windup clamp
  EXPECT_TRUE(c.limited & kIntegralClamp);
  s.reset();
  EXPECT_EQ(s.integral().norm(), 0.0);
  // A disturbance-only estimate (kFF) keeps the proportional law.
  est::FixationVelocity xk = kff(Eigen::Vector3d(0.2, 0, 0));
  s.update(d, kin::KinStatus::ok, q, xk, dt, c);
  EXPECT_EQ(s.integral().norm(), 0.0);
  Eigen::Vector3d qE;
  decoupled_law(d, {}, xk, DlsParams{}, qN_expected, qE);
  EXPECT_LT((c.q_N_dot - qN_expected).norm(), 1e-12);
}

TEST_F(StabilizerFixture, PositionHoldPullsTheFixationPointBack) {
  StabilizerParams p = unlimited(Law::decoupled);
  p.position_gain = 0.5;
  p.position_error_limit = 0.05;
  Stabilizer s(r, p);
  StabilizerCommand c;
  const est::FixationVelocity still;  // no disturbance
  s.update(d, kin::KinStatus::ok, q, still, dt, c);
  ASSERT_TRUE(s.has_reference());
  EXPECT_LT((s.reference() - d.x_fp).norm(), 1e-15);
  EXPECT_LT(c.q_E_dot.norm(), 1e-15);  // at the reference: nothing to do
  // The gaze drifted 2 cm: the eyes move x_fp back at 0.5 1/s.
  const Eigen::Vector3d offset(0.0, 0.02, 0.0);
  s.set_reference(d.x_fp - offset);
  s.update(d, kin::KinStatus::ok, q, still, dt, c);
  const Vector6d motion = total_motion(d, Eigen::Vector3d::Zero(), c.q_N_dot, c.q_E_dot);
  EXPECT_LT((motion.head<3>() + 0.5 * offset).norm(), 1e-12);
  EXPECT_EQ(c.q_N_dot.norm(), 0.0);
  // A large error is clamped.
  s.set_reference(d.x_fp - Eigen::Vector3d(0.0, 0.0, 1.0));
  s.update(d, kin::KinStatus::ok, q, still, dt, c);
  EXPECT_NEAR(total_motion(d, Eigen::Vector3d::Zero(), c.q_N_dot, c.q_E_dot).head<3>().norm(), 0.5 * 0.05, 1e-12);
  s.reset();
  EXPECT_FALSE(s.has_reference());
}

}  // namespace
}  // namespace gazestab::stab
