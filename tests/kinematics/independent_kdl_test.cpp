// An independent implementation: Orocos KDL chains built from DH tables typed in here from
// shared/reference/icub-head-kinematics.md §1 (not from the toml files), the IMU end transform as
// the 2014 virtual DH link, and the fixation point by a dynamic-size least-squares solve of
// min |o_l + a z_l - o_r - b z_r| (not the paper's closed form). Checks the toml values, the
// part-to-chain mapping, FK, x_fp and J_TN of gazestab_kinematics on random poses.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <numbers>
#include <random>
#include <string>

#include "kin_test_support.hpp"

namespace gazestab::kin::test {
namespace {

constexpr double kPi = std::numbers::pi;

struct Dh {
  double A, D, alpha, offset;
};

/// Torso+neck rows of the eye chain (chain order: torso pitch, roll, yaw, neck pitch, roll, yaw),
/// the IMU chain's neck-yaw row, and the tilt row's D of the left eye (the right has +0.034).
struct Tables {
  std::array<Dh, 6> tn;
  Dh imu_neck_yaw;
};

Tables tables(const std::string& name) {
  const Dh torso_pitch{0.032, 0.0, kPi / 2, 0.0};
  const Dh torso_roll{0.0, -0.0055, kPi / 2, -kPi / 2};
  if (name == "icub-v1") {
    return {{torso_pitch, torso_roll, Dh{0.00231, -0.1933, -kPi / 2, -kPi / 2},
             Dh{0.033, 0.0, kPi / 2, kPi / 2}, Dh{0.0, 0.001, -kPi / 2, -kPi / 2},
             Dh{-0.054, 0.0825, -kPi / 2, kPi / 2}},
            Dh{0.0225, 0.1005, -kPi / 2, kPi / 2}};
  }
  return {{torso_pitch, torso_roll, Dh{0.0, -0.2233, -kPi / 2, -kPi / 2},
           Dh{0.0095, 0.0, kPi / 2, kPi / 2}, Dh{0.0, 0.0, -kPi / 2, -kPi / 2},
           Dh{-0.0509, 0.08205, -kPi / 2, kPi / 2}},
          Dh{0.0185, 0.1108, -kPi / 2, kPi / 2}};
}

KDL::Segment revolute(const Dh& l) {
  // KDL: pose(q) = RotZ(q) * tip, and Frame::DH(a, alpha, d, theta) is standard DH, so the
  // offset goes into the tip's theta (KDL 1.5's RotZ joint ignores its own offset argument).
  return KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(l.A, l.alpha, l.D, l.offset));
}

KDL::Segment fixed(const KDL::Frame& f) { return KDL::Segment(KDL::Joint(KDL::Joint::None), f); }

const KDL::Frame kH0(KDL::Rotation(0, -1, 0, 0, 0, -1, 1, 0, 0), KDL::Vector::Zero());

KDL::Chain torso_neck_chain(const Tables& t) {
  KDL::Chain c;
  c.addSegment(fixed(kH0));
  for (const Dh& l : t.tn) c.addSegment(revolute(l));
  return c;
}

KDL::Chain eye_chain(const Tables& t, double tilt_D) {
  KDL::Chain c = torso_neck_chain(t);
  c.addSegment(revolute({0.0, tilt_D, -kPi / 2, 0.0}));
  c.addSegment(revolute({0.0, 0.0, kPi / 2, -kPi / 2}));
  return c;
}

KDL::Chain imu_chain(const Tables& t) {
  KDL::Chain c;
  c.addSegment(fixed(kH0));
  for (std::size_t i = 0; i < 5; ++i) c.addSegment(revolute(t.tn[i]));
  c.addSegment(revolute(t.imu_neck_yaw));
  c.addSegment(fixed(KDL::Frame::DH(0.0, kPi / 2, 0.0066, 0.0)));  // 2014's blocked 7th link
  return c;
}

Eigen::Vector3d to_eigen(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Matrix3d to_eigen(const KDL::Rotation& R) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = R(i, j);
  }
  return m;
}

KDL::Frame fk(const KDL::Chain& c, const KDL::JntArray& q) {
  KDL::ChainFkSolverPos_recursive solver(c);
  KDL::Frame f;
  EXPECT_GE(solver.JntToCart(q, f), 0);
  return f;
}

TEST(HeadKinematicsIndependent, KdlAndLeastSquaresAgree) {
  std::mt19937_64 rng(11);
  for (const char* name : kRobotNames) {
    SCOPED_TRACE(name);
    const RobotDescription& r = robot(name);
    const Tables t = tables(name);
    const KDL::Chain left = eye_chain(t, -0.034);
    const KDL::Chain right = eye_chain(t, +0.034);
    const KDL::Chain imu = imu_chain(t);
    double worst_x_fp = 0.0;
    double worst_J_TN = 0.0;
    for (int n = 0; n < 500; ++n) {
      const JointVector q = random_pose(r, rng);
      HeadKinematicsData d;
      ASSERT_EQ(compute(r, q, d), KinStatus::ok);

      // Chain order written out here: torso pitch, roll, yaw = part 2, 1, 0.
      KDL::JntArray q_tn(6);
      q_tn(0) = q(2);
      q_tn(1) = q(1);
      q_tn(2) = q(0);
      for (unsigned i = 3; i < 6; ++i) q_tn(i) = q(i);
      KDL::JntArray q_l(8);
      KDL::JntArray q_r(8);
      for (unsigned i = 0; i < 6; ++i) q_l(i) = q_r(i) = q_tn(i);
      q_l(6) = q_r(6) = q(6);
      q_l(7) = q(7) + q(8) / 2;
      q_r(7) = q(7) - q(8) / 2;

      const KDL::Frame F_l = fk(left, q_l);
      const KDL::Frame F_r = fk(right, q_r);
      const KDL::Frame F_imu = fk(imu, q_tn);
      const Eigen::Vector3d o_l = to_eigen(F_l.p);
      const Eigen::Vector3d o_r = to_eigen(F_r.p);
      const Eigen::Vector3d z_l = to_eigen(F_l.M.UnitZ());
      const Eigen::Vector3d z_r = to_eigen(F_r.M.UnitZ());
      EXPECT_LT((o_l - d.o_left).norm(), 1e-13);
      EXPECT_LT((o_r - d.o_right).norm(), 1e-13);
      EXPECT_LT((to_eigen(F_l.M) - d.H_left.block<3, 3>(0, 0)).norm(), 1e-13);
      EXPECT_LT((to_eigen(F_r.M) - d.H_right.block<3, 3>(0, 0)).norm(), 1e-13);
      EXPECT_LT((to_eigen(F_imu.p) - d.x_imu).norm(), 1e-13);
      EXPECT_LT((to_eigen(F_imu.M) - d.R_root_imu).norm(), 1e-13);

      // Least squares on [z_l, -z_r] [a; b] = o_r - o_l, with dynamic-size Eigen.
      Eigen::MatrixXd A(3, 2);
      A.col(0) = z_l;
      A.col(1) = -z_r;
      const Eigen::VectorXd ab = A.colPivHouseholderQr().solve(Eigen::VectorXd(o_r - o_l));
      const Eigen::Vector3d x_fp = 0.5 * (o_l + ab(0) * z_l + o_r + ab(1) * z_r);
      const double e_fp = (x_fp - d.x_fp).norm() / x_fp.norm();
      worst_x_fp = std::max(worst_x_fp, e_fp);
      EXPECT_LT(e_fp, 1e-9) << "pose " << n;

      // J_TN: KDL's Jacobian of the head chain with a fixed tip at x_fp (rigid with the head).
      KDL::Chain head = torso_neck_chain(t);
      const KDL::Frame F_head = fk(head, q_tn);
      const KDL::Vector x_fp_head = F_head.Inverse(KDL::Vector(x_fp(0), x_fp(1), x_fp(2)));
      head.addSegment(fixed(KDL::Frame(x_fp_head)));
      KDL::ChainJntToJacSolver jac_solver(head);
      KDL::Jacobian J(6);
      ASSERT_GE(jac_solver.JntToJac(q_tn, J), 0);
      const std::array<int, 6> part_of_chain = {2, 1, 0, 3, 4, 5};
      for (int k = 0; k < 6; ++k) {
        const Eigen::Matrix<double, 6, 1> col = J.data.col(k);
        const double e = (col - d.J_TN.col(part_of_chain[static_cast<std::size_t>(k)])).norm() /
                         col.norm();
        worst_J_TN = std::max(worst_J_TN, e);
        EXPECT_LT(e, 1e-9) << "J_TN chain column " << k << " pose " << n;
      }
    }
    std::printf("%s vs KDL + least squares, 500 poses: worst relative x_fp %.3g, J_TN %.3g\n", name,
                worst_x_fp, worst_J_TN);
  }
}

}  // namespace
}  // namespace gazestab::kin::test
