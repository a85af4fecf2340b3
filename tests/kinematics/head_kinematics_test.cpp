// gazestab_kinematics against the reference FK values (icub-head-kinematics.md §1.7), central
// finite differences of its analytic Jacobians, symmetry, the singular pose and heap use.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "kin_test_support.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::kin::test {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

HeadKinematicsData run(const RobotDescription& r, const JointVector& q,
                       KinStatus expected = KinStatus::ok) {
  HeadKinematicsData d;
  EXPECT_EQ(compute(r, q, d), expected);
  return d;
}

void expect_near(const Vector3d& actual, const Vector3d& expected, double tol) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(actual(i), expected(i), tol) << "component " << i;
}

// ---------------------------------------------------------------- reference FK values (§1.7)

struct ReferenceFk {
  const char* robot;
  Vector3d eye;  // right eye origin at q = 0; the left one has y negated
  Vector3d imu;
};

TEST(HeadKinematics, ReferenceValuesAtZero) {
  const ReferenceFk refs[] = {
      {"icub-v1", {-0.06281, 0.034, 0.3408}, {0.01369, 0.0066, 0.3588}},
      {"icub-v2", {-0.0564, 0.034, 0.34685}, {0.0130, 0.0066, 0.3756}},
  };
  Matrix3d R_eye;
  R_eye << 0, 0, -1, 1, 0, 0, 0, -1, 0;
  for (const auto& ref : refs) {
    SCOPED_TRACE(ref.robot);
    HeadKinematicsData d;
    // Vergence 0 at q = 0: the frames are valid, only the fixation point is undefined.
    EXPECT_EQ(compute(robot(ref.robot), JointVector::Zero(), d), KinStatus::parallel_axes);
    // The table gives 4-5 significant digits.
    expect_near(d.o_right, ref.eye, 6e-5);
    expect_near(d.o_left, Vector3d(ref.eye.x(), -ref.eye.y(), ref.eye.z()), 6e-5);
    expect_near(d.x_imu, ref.imu, 6e-5);
    EXPECT_TRUE(d.R_root_imu.isApprox(Matrix3d::Identity(), 1e-12));
    EXPECT_TRUE((d.H_left.block<3, 3>(0, 0).isApprox(R_eye, 1e-12)));
    EXPECT_TRUE((d.H_right.block<3, 3>(0, 0).isApprox(R_eye, 1e-12)));
    // Optical axes point forward (-x of the root frame).
    expect_near(d.z_left, Vector3d(-1, 0, 0), 1e-12);
    expect_near(d.z_right, Vector3d(-1, 0, 0), 1e-12);
    // Baseline 68 mm.
    EXPECT_NEAR((d.o_left - d.o_right).norm(), 0.068, 1e-12);
  }
}

TEST(HeadKinematics, FixationPointReferenceV2) {
  const RobotDescription& r = robot("icub-v2");
  const struct { double vergence_deg, x; } cases[] = {{5.0, -0.835}, {10.0, -0.445}, {20.0, -0.249}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.vergence_deg);
    const HeadKinematicsData d = run(r, q_deg(0, 0, 0, 0, 0, 0, 0, 0, c.vergence_deg));
    EXPECT_NEAR(d.x_fp.x(), c.x, 6e-4);
    EXPECT_NEAR(d.x_fp.y(), 0.0, 1e-12);
    EXPECT_NEAR(d.x_fp.z(), 0.3468, 6e-5);
    // Closed form for symmetric vergence: the eyes' x minus 0.034 / tan(vergence / 2).
    EXPECT_NEAR(d.x_fp.x(), -0.0564 - 0.034 / std::tan(0.5 * c.vergence_deg * kDeg), 1e-4);
    // Both feet of the common perpendicular coincide (coplanar rays) and tau is the range.
    EXPECT_NEAR(d.tau_left, d.tau_right, 1e-12);
    EXPECT_GT(d.tau_left, 0.0);
  }
}

TEST(HeadKinematics, FixationPointFreeFunctionMatchesCompute) {
  const RobotDescription& r = robot("icub-v2");
  const HeadKinematicsData d = run(r, q_deg(10, -5, 20, -10, 5, 15, -8, 12, 9));
  Vector3d x_fp = Vector3d::Constant(42.0);
  ASSERT_EQ(fixation_point(d.o_left, d.z_left, d.o_right, d.z_right, x_fp), KinStatus::ok);
  EXPECT_TRUE(x_fp.isApprox(d.x_fp, 1e-14));
  // Equidistant from both rays: the midpoint of the common perpendicular.
  const Vector3d P_l = d.o_left + d.tau_left * d.z_left;
  const Vector3d P_r = d.o_right + d.tau_right * d.z_right;
  EXPECT_NEAR((P_l - P_r).dot(d.z_left), 0.0, 1e-12);
  EXPECT_NEAR((P_l - P_r).dot(d.z_right), 0.0, 1e-12);
}

// ---------------------------------------------------------------- symmetry, singular pose

TEST(HeadKinematics, MirrorSymmetryOfVersion) {
  std::mt19937_64 rng(7);
  for (const char* name : kRobotNames) {
    SCOPED_TRACE(name);
    const RobotDescription& r = robot(name);
    for (int i = 0; i < 200; ++i) {
      JointVector q = random_pose(r, rng);
      q.head<6>().setZero();
      JointVector q_mirror = q;
      q_mirror(index(Joint::eyes_version)) = -q(index(Joint::eyes_version));
      const HeadKinematicsData a = run(r, q);
      const HeadKinematicsData b = run(r, q_mirror);
      const double tol = 1e-12 * std::max(1.0, a.x_fp.norm());
      EXPECT_NEAR(b.x_fp.x(), a.x_fp.x(), tol);
      EXPECT_NEAR(b.x_fp.y(), -a.x_fp.y(), tol);
      EXPECT_NEAR(b.x_fp.z(), a.x_fp.z(), tol);
      if (q(index(Joint::eyes_version)) > 1e-3) {
        EXPECT_GT(std::abs(a.x_fp.y()), 1e-6);
      }
    }
  }
}

void fill_nan(HeadKinematicsData& d) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto& H : d.oMi) H.setConstant(nan);
  d.H_left.setConstant(nan);
  d.H_right.setConstant(nan);
  d.H_imu.setConstant(nan);
  d.o_left.setConstant(nan);
  d.o_right.setConstant(nan);
  d.z_left.setConstant(nan);
  d.z_right.setConstant(nan);
  d.x_fp.setConstant(nan);
  d.tau_left = nan;
  d.tau_right = nan;
  d.J_E.setConstant(nan);
  d.J_E_w.setConstant(nan);
  d.J_TN.setConstant(nan);
  d.x_imu.setConstant(nan);
  d.R_root_imu.setConstant(nan);
}

bool all_finite(const HeadKinematicsData& d) {
  bool ok = d.H_left.allFinite() && d.H_right.allFinite() && d.H_imu.allFinite() &&
            d.o_left.allFinite() && d.o_right.allFinite() && d.z_left.allFinite() &&
            d.z_right.allFinite() && d.x_fp.allFinite() && std::isfinite(d.tau_left) &&
            std::isfinite(d.tau_right) && d.J_E.allFinite() && d.J_E_w.allFinite() &&
            d.J_TN.allFinite() && d.x_imu.allFinite() && d.R_root_imu.allFinite();
  for (const auto& H : d.oMi) ok = ok && H.allFinite();
  return ok;
}

TEST(HeadKinematics, ParallelAxesGiveStatusAndNoNaN) {
  for (const char* name : kRobotNames) {
    SCOPED_TRACE(name);
    const RobotDescription& r = robot(name);
    for (const JointVector& q : {q_deg(0, 0, 0, 0, 0, 0, 0, 0, 0), q_deg(20, 10, 30, -10, 5, 20, 0, 0, 0),
                                 q_deg(0, 0, 0, 0, 0, 0, -20, 25, 0), q_deg(0, 0, 0, 0, 0, 0, 0, 0, 1e-3)}) {
      HeadKinematicsData d;
      fill_nan(d);
      EXPECT_EQ(compute(r, q, d), KinStatus::parallel_axes);
      EXPECT_TRUE(all_finite(d));
      EXPECT_TRUE(d.x_fp.isZero(0.0));
      EXPECT_TRUE(d.J_E.isZero(0.0));
      EXPECT_TRUE(d.J_TN.topRows<3>().isZero(0.0));
      // The frames and rotational rows stay valid.
      EXPECT_NEAR(d.z_left.norm(), 1.0, 1e-12);
      EXPECT_NEAR(d.J_TN.bottomRows<3>().col(0).norm(), 1.0, 1e-12);
    }
    // Just above the tolerance the fixation point is defined (and far away).
    HeadKinematicsData d;
    EXPECT_EQ(compute(r, q_deg(0, 0, 0, 0, 0, 0, 0, 0, 0.2), d), KinStatus::ok);
    EXPECT_LT(d.x_fp.x(), -15.0);
  }
}

TEST(HeadKinematics, NonFiniteJointsGiveStatusAndNoNaN) {
  const RobotDescription& r = robot("icub-v2");
  JointVector q = q_deg(0, 0, 0, 0, 0, 0, 0, 0, 10);
  q(index(Joint::neck_roll)) = std::numeric_limits<double>::quiet_NaN();
  HeadKinematicsData d;
  fill_nan(d);
  EXPECT_EQ(compute(r, q, d), KinStatus::non_finite_joints);
  EXPECT_TRUE(all_finite(d));
  q(index(Joint::neck_roll)) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(compute(r, q, d), KinStatus::non_finite_joints);
  EXPECT_TRUE(all_finite(d));
}

template <typename M>
bool same_bits(const M& a, const M& b) {
  return std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * static_cast<std::size_t>(a.size())) == 0;
}

void expect_same_outputs(const HeadKinematicsData& moved, const HeadKinematicsData& fresh, int k) {
  for (std::size_t i = 0; i < 7; ++i) EXPECT_TRUE(same_bits(moved.oMi[i], fresh.oMi[i])) << k;
  EXPECT_TRUE(same_bits(moved.H_left, fresh.H_left) && same_bits(moved.H_right, fresh.H_right)) << k;
  EXPECT_TRUE(same_bits(moved.o_left, fresh.o_left) && same_bits(moved.o_right, fresh.o_right)) << k;
  EXPECT_TRUE(same_bits(moved.z_left, fresh.z_left) && same_bits(moved.z_right, fresh.z_right)) << k;
  EXPECT_TRUE(same_bits(moved.H_imu, fresh.H_imu) && same_bits(moved.R_root_imu, fresh.R_root_imu)) << k;
  EXPECT_TRUE(same_bits(moved.x_imu, fresh.x_imu) && same_bits(moved.x_fp, fresh.x_fp)) << k;
  EXPECT_TRUE(same_bits(moved.J_E, fresh.J_E) && same_bits(moved.J_E_w, fresh.J_E_w)) << k;
  EXPECT_TRUE(same_bits(moved.J_TN, fresh.J_TN)) << k;
  EXPECT_EQ(std::memcmp(&moved.tau_left, &fresh.tau_left, sizeof(double)), 0) << k;
  EXPECT_EQ(std::memcmp(&moved.tau_right, &fresh.tau_right, sizeof(double)), 0) << k;
}

TEST(HeadKinematics, ComputeMovedIsComputeBitForBit) {
  // The torso and neck held over some cycles (one of them with -0 for +0: its sines differ in
  // sign), the eyes moving, non-finite cycles (a torso angle; an eye's, the torso and neck
  // held) and a parallel-axes one among them.
  const RobotDescription& r = robot("icub-v2");
  const HeadKinematics kin(r);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-0.4, 0.4);
  JointVector q = q_deg(0, 0, 0, 0, 0, 0, 0, 0, 10);
  HeadKinematicsData moved;
  int kept = 0;
  for (int k = 0; k < 200; ++k) {
    if (k % 3 == 0) {
      for (int i = 0; i < 6; ++i) q(i) = angle(rng);
    }
    if (k % 7 == 0) q(index(Joint::neck_yaw)) = 0.0;
    if (k % 7 == 1) q(index(Joint::neck_yaw)) = -0.0;
    for (int i = 6; i < kNumJoints; ++i) q(i) = 0.2 + 0.5 * angle(rng);
    JointVector q_k = q;
    if (k == 50) q_k(index(Joint::torso_roll)) = std::numeric_limits<double>::quiet_NaN();
    if (k == 121) q_k(index(Joint::eyes_version)) = std::numeric_limits<double>::infinity();
    if (k == 80) q_k(index(Joint::eyes_vergence)) = 0.0;
    const bool keeps = moved.frames_valid && std::memcmp(moved.q_of_outputs.data(), q_k.data(), 6 * sizeof(double)) == 0;
    kept += keeps ? 1 : 0;
    HeadKinematicsData fresh;
    const KinStatus status = compute(kin, q_k, fresh);
    ASSERT_EQ(compute_moved(kin, q_k, moved), status) << k;
    EXPECT_EQ(status, k == 50 || k == 121 ? KinStatus::non_finite_joints
                      : k == 80              ? KinStatus::parallel_axes
                                             : KinStatus::ok);
    expect_same_outputs(moved, fresh, k);
  }
  EXPECT_GT(kept, 50);  // the frames were kept on many cycles
}

TEST(HeadKinematics, ComputeMovedSkipsOnlyWhatDidNotMove) {
  // Cycles moving different subsets of the joints by a step each output sees: none (everything
  // kept), one eye joint, the eyes, one torso or neck joint, all; an eye at -0 after +0, a
  // parallel-axes pose held (its status kept), a non-finite eye held over two cycles.
  const RobotDescription& r = robot("icub-v2");
  const HeadKinematics kin(r);
  std::mt19937_64 rng(14);
  std::uniform_int_distribution<int> pick(0, kNumJoints - 1);
  JointVector q = q_deg(5, -3, 8, -4, 2, 6, -5, 3, 12);
  HeadKinematicsData moved;
  int all_kept = 0;
  int eyes_only = 0;
  for (int k = 0; k < 400; ++k) {
    JointVector q_k = q;
    switch (k % 8) {
      case 0: case 1: break;  // nothing moved
      case 2: q_k(6 + pick(rng) % 3) += 1e-3; break;
      case 3: q_k.tail<3>() += Eigen::Vector3d(-1e-3, 2e-3, 1e-3); break;
      case 4: q_k(pick(rng) % 6) -= 2e-3; break;
      case 5: q_k.array() += 1e-3; break;
      case 6: q_k(index(Joint::eyes_version)) = k % 16 == 6 ? 0.0 : -0.0; break;
      default: break;
    }
    q = q_k;
    if (k >= 100 && k < 104) q_k(index(Joint::eyes_vergence)) = 0.0;
    if (k >= 200 && k < 203) q_k(index(Joint::eyes_tilt)) = std::numeric_limits<double>::quiet_NaN();
    const bool nine_kept = moved.frames_valid && std::memcmp(moved.q_of_outputs.data(), q_k.data(), sizeof(q_k)) == 0;
    const bool eyes_moved = moved.frames_valid && !nine_kept &&
                            std::memcmp(moved.q_of_outputs.data(), q_k.data(), 6 * sizeof(double)) == 0;
    all_kept += nine_kept ? 1 : 0;
    eyes_only += eyes_moved ? 1 : 0;
    HeadKinematicsData fresh;
    const KinStatus status = compute(kin, q_k, fresh);
    ASSERT_EQ(compute_moved(kin, q_k, moved), status) << k;
    EXPECT_EQ(status, k >= 200 && k < 203   ? KinStatus::non_finite_joints
                      : k >= 100 && k < 104 ? KinStatus::parallel_axes
                                            : KinStatus::ok) << k;
    expect_same_outputs(moved, fresh, k);
  }
  EXPECT_GT(all_kept, 80);
  EXPECT_GT(eyes_only, 80);
}

TEST(HeadKinematics, StatusNames) {
  EXPECT_STREQ(to_string(KinStatus::ok), "ok");
  EXPECT_NE(std::string(to_string(KinStatus::parallel_axes)).find("parallel"), std::string::npos);
}

// ---------------------------------------------------------------- finite differences

/// Angular velocity w such that R(q + h) ~ exp([2 h w]x) R(q - h).
Vector3d omega_fd(const Matrix3d& R_plus, const Matrix3d& R_minus, double h) {
  const Matrix3d M = R_plus * R_minus.transpose();
  return Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1)) / (4.0 * h);
}

double column_relative_error(const Eigen::VectorXd& analytic, const Eigen::VectorXd& fd) {
  return (analytic - fd).norm() / fd.norm();
}

struct WorstErrors {
  double J_E = 0.0;
  double J_E_w = 0.0;
  double J_TN = 0.0;
};

/// Fourth-order central difference (5-point stencil) of x_fp and of the camera rotations along
/// joint j. The stencil matters: near the minimum vergence (1 deg) x_fp is ~4 m away, its
/// rounding noise (~1e-12 m) swamps a 2-point difference with a small step, and its high
/// derivatives (~b / vergence^5) bias one with a large step.
struct Derivatives {
  Vector3d v;        // d x_fp / d q_j
  Vector3d w_left;   // left camera angular velocity per unit q_j
  Vector3d w_right;  // right camera angular velocity per unit q_j
};

Derivatives central_difference(const RobotDescription& r, const JointVector& q, int j, double h) {
  const HeadKinematicsData d = run(r, q);
  Derivatives out{Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero()};
  const double weights[] = {8.0, -1.0};  // for offsets h and 2h
  for (int k = 0; k < 2; ++k) {
    const double step = (k + 1) * h;
    JointVector qp = q;
    JointVector qm = q;
    qp(j) += step;
    qm(j) -= step;
    const HeadKinematicsData dp = run(r, qp);
    const HeadKinematicsData dm = run(r, qm);
    // Differences relative to the centre keep the rounding of large x_fp out of the sum.
    out.v += weights[k] * ((dp.x_fp - d.x_fp) - (dm.x_fp - d.x_fp)) / (12.0 * h);
    // omega_fd gives (theta(+step) - theta(-step)) / (2 step) to O(step^2) in the rotation
    // angle, so it needs the same 4th-order combination: weights times 2 step / (12 h).
    out.w_left += weights[k] * 2.0 * step / (12.0 * h) *
                  omega_fd(dp.H_left.block<3, 3>(0, 0), dm.H_left.block<3, 3>(0, 0), step);
    out.w_right += weights[k] * 2.0 * step / (12.0 * h) *
                   omega_fd(dp.H_right.block<3, 3>(0, 0), dm.H_right.block<3, 3>(0, 0), step);
  }
  return out;
}

WorstErrors check_jacobians_fd(const RobotDescription& r, int poses, std::uint64_t seed) {
  constexpr double h = 1e-4;
  std::mt19937_64 rng(seed);
  WorstErrors worst;
  for (int n = 0; n < poses; ++n) {
    const JointVector q = random_pose(r, rng);
    const HeadKinematicsData d = run(r, q);
    for (int j = 0; j < kNumJoints; ++j) {
      const Derivatives fd = central_difference(r, q, j, h);
      if (j < 6) {
        // x_fp is rigid with the head under torso/neck motion; the head rotates like a camera.
        Eigen::Matrix<double, 6, 1> col_fd;
        col_fd << fd.v, fd.w_left;
        const double e = column_relative_error(d.J_TN.col(j), col_fd);
        worst.J_TN = std::max(worst.J_TN, e);
        EXPECT_LT(e, 1e-6) << "J_TN column " << j << " pose " << n;
        EXPECT_LT((fd.w_right - fd.w_left).norm(), 1e-9);
      } else {
        const double e = column_relative_error(d.J_E.col(j - 6), fd.v);
        worst.J_E = std::max(worst.J_E, e);
        EXPECT_LT(e, 1e-6) << "J_E column " << j - 6 << " pose " << n;
        // The cyclopean rotation: mean of both cameras' angular velocities (unit-scale columns).
        const double e_w = (d.J_E_w.col(j - 6) - 0.5 * (fd.w_left + fd.w_right)).norm();
        worst.J_E_w = std::max(worst.J_E_w, e_w);
        EXPECT_LT(e_w, 1e-6) << "J_E_w column " << j - 6 << " pose " << n;
      }
    }
    // The eyes do not move the IMU.
    JointVector q_eyes = q;
    q_eyes.tail<3>() += Eigen::Vector3d(0.1, -0.1, 0.05);
    const HeadKinematicsData de = run(r, q_eyes);
    EXPECT_TRUE(de.H_imu.isApprox(d.H_imu, 1e-15));
  }
  return worst;
}

TEST(HeadKinematics, JacobiansMatchFiniteDifferencesV1) {
  const WorstErrors w = check_jacobians_fd(robot("icub-v1"), 1000, 1);
  std::printf("icub-v1 worst relative error over 1000 poses: J_E %.3g, J_TN %.3g, J_E_w (abs) %.3g\n",
              w.J_E, w.J_TN, w.J_E_w);
  RecordProperty("worst_J_E", std::to_string(w.J_E));
  RecordProperty("worst_J_TN", std::to_string(w.J_TN));
}

TEST(HeadKinematics, JacobiansMatchFiniteDifferencesV2) {
  const WorstErrors w = check_jacobians_fd(robot("icub-v2"), 1000, 2);
  std::printf("icub-v2 worst relative error over 1000 poses: J_E %.3g, J_TN %.3g, J_E_w (abs) %.3g\n",
              w.J_E, w.J_TN, w.J_E_w);
  RecordProperty("worst_J_E", std::to_string(w.J_E));
  RecordProperty("worst_J_TN", std::to_string(w.J_TN));
}

TEST(HeadKinematics, JTNEAssembly) {
  const HeadKinematicsData d = run(robot("icub-v2"), q_deg(5, 5, 5, 5, 5, 5, 5, 5, 5));
  Matrix6x9d J_TNE;
  J_TNE.setConstant(std::numeric_limits<double>::quiet_NaN());
  assemble_J_TNE(d, J_TNE);
  EXPECT_TRUE(J_TNE.allFinite());
  EXPECT_TRUE((J_TNE.leftCols<6>() == d.J_TN));
  EXPECT_TRUE((J_TNE.block<3, 3>(0, 6) == d.J_E));
  EXPECT_TRUE((J_TNE.block<3, 3>(3, 6) == d.J_E_w));
}

// ---------------------------------------------------------------- torso order

TEST(HeadKinematics, TorsoColumnsInPartOrder) {
  // At q = 0 the torso yaw axis is vertical, the pitch axis lateral (root y) and roll's along x.
  const HeadKinematicsData d = run(robot("icub-v2"), q_deg(0, 0, 0, 0, 0, 0, 0, 0, 10));
  const auto w = d.J_TN.bottomRows<3>();
  EXPECT_NEAR(std::abs(w(2, index(Joint::torso_yaw))), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(w(0, index(Joint::torso_roll))), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(w(1, index(Joint::torso_pitch))), 1.0, 1e-12);
}

// ---------------------------------------------------------------- heap

TEST(HeadKinematicsDeathTest, MallocGuardIsActive) {
  // Proves the guard below would catch a heap allocation in this build.
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(4, 4);
        m.setZero();
      },
      "is_malloc_allowed");
}

TEST(HeadKinematics, NoHeapAllocation) {
  std::mt19937_64 rng(3);
  for (const char* name : kRobotNames) {
    const RobotDescription& r = robot(name);
    HeadKinematicsData d;
    Matrix6x9d J_TNE;
    Vector3d x_fp;
    int ok = 0;
    for (int i = 0; i < 100; ++i) {
      const JointVector q = random_pose(r, rng, 0.0);
      Eigen::internal::set_is_malloc_allowed(false);
      const KinStatus s = compute(r, q, d);
      assemble_J_TNE(d, J_TNE);
      (void)fixation_point(d.o_left, d.z_left, d.o_right, d.z_right, x_fp);
      Eigen::internal::set_is_malloc_allowed(true);
      ok += s == KinStatus::ok ? 1 : 0;
    }
    EXPECT_GT(ok, 90);
  }
}

TEST(HeadKinematics, SinCosWithinAnUlpOrTwoOfTheLibrary) {
  double worst = 0.0;
  for (double a = -20.0; a <= 20.0; a += 1.0 / 4096.0 + 1e-9) {  // every quadrant, off the grid
    double s = 0.0;
    double c = 0.0;
    sin_cos(a, s, c);
    worst = std::max({worst, std::abs(s - std::sin(a)), std::abs(c - std::cos(a))});
  }
  EXPECT_LE(worst, 3e-16);
  for (const double a : {0.0, -0.0, 1e-300, 1e5, -1e5, 3e7, -1e300}) {  // ends, and beyond the range
    double s = 0.0;
    double c = 0.0;
    sin_cos(a, s, c);
    EXPECT_NEAR(s, std::sin(a), 3e-16 * std::max(1.0, std::abs(a) * 1e-5)) << a;
    EXPECT_NEAR(c, std::cos(a), 3e-16 * std::max(1.0, std::abs(a) * 1e-5)) << a;
  }
}

}  // namespace
}  // namespace gazestab::kin::test
