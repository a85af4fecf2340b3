// An independent implementation of the head kinematics: Orocos KDL chains built from DH tables
// typed in here from ../shared/reference/icub-head-kinematics.md §1 (not from the toml files), the
// IMU end transform as the 2014 virtual DH link, and the fixation point by a dynamic-size
// least-squares solve of min |o_l + a z_l - o_r - b z_r| (not the paper's closed form).
// Shared by the independent-implementation test and the benchmarks.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <numbers>
#include <string>

#include "kinematics/head_kinematics.hpp"

namespace gazestab::kin::test {

inline constexpr double kPi = std::numbers::pi;

struct Dh {
  double A, D, alpha, offset;
};

/// Torso+neck rows of the eye chain (chain order: torso pitch, roll, yaw, neck pitch, roll, yaw),
/// the IMU chain's neck-yaw row, and the tilt row's D of the left eye (the right has +0.034).
struct Tables {
  std::array<Dh, 6> tn;
  Dh imu_neck_yaw;
};

inline Tables tables(const std::string& name) {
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

inline KDL::Segment revolute(const Dh& l) {
  // KDL: pose(q) = RotZ(q) * tip, and Frame::DH(a, alpha, d, theta) is standard DH, so the
  // offset goes into the tip's theta (KDL 1.5's RotZ joint ignores its own offset argument).
  return KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(l.A, l.alpha, l.D, l.offset));
}

inline KDL::Segment fixed(const KDL::Frame& f) { return KDL::Segment(KDL::Joint(KDL::Joint::None), f); }

inline const KDL::Frame kH0(KDL::Rotation(0, -1, 0, 0, 0, -1, 1, 0, 0), KDL::Vector::Zero());

inline KDL::Chain torso_neck_chain(const Tables& t) {
  KDL::Chain c;
  c.addSegment(fixed(kH0));
  for (const Dh& l : t.tn) c.addSegment(revolute(l));
  return c;
}

inline KDL::Chain eye_chain(const Tables& t, double tilt_D) {
  KDL::Chain c = torso_neck_chain(t);
  c.addSegment(revolute({0.0, tilt_D, -kPi / 2, 0.0}));
  c.addSegment(revolute({0.0, 0.0, kPi / 2, -kPi / 2}));
  return c;
}

inline KDL::Chain imu_chain(const Tables& t) {
  KDL::Chain c;
  c.addSegment(fixed(kH0));
  for (std::size_t i = 0; i < 5; ++i) c.addSegment(revolute(t.tn[i]));
  c.addSegment(revolute(t.imu_neck_yaw));
  c.addSegment(fixed(KDL::Frame::DH(0.0, kPi / 2, 0.0066, 0.0)));  // 2014's blocked 7th link
  return c;
}

inline Eigen::Vector3d to_eigen(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Matrix3d to_eigen(const KDL::Rotation& R) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = R(i, j);
  }
  return m;
}

struct KdlHeadResult {
  Eigen::Vector3d o_l, o_r, z_l, z_r, x_imu, x_fp;
  Eigen::Matrix3d R_l, R_r, R_imu;
  Eigen::Matrix<double, 6, 6> J_TN_chain;  ///< columns in chain order (torso pitch, roll, yaw, neck)
};

/// The KDL chains and solvers of one robot, built once.
class KdlHead {
 public:
  explicit KdlHead(const std::string& name)
      : t_(tables(name)),
        head_(torso_neck_chain(t_)),
        left_(eye_chain(t_, -0.034)),
        right_(eye_chain(t_, +0.034)),
        imu_(imu_chain(t_)),
        fk_head_(head_), fk_left_(left_), fk_right_(right_), fk_imu_(imu_), jac_(head_),
        q_tn_(6), q_l_(8), q_r_(8), J_(6) {}

  /// `q` in robot-part order, rad. Returns false if a KDL solver failed.
  bool compute(const JointVector& q, KdlHeadResult& out) {
    // Chain order written out here: torso pitch, roll, yaw = part 2, 1, 0.
    q_tn_(0) = q(2);
    q_tn_(1) = q(1);
    q_tn_(2) = q(0);
    for (unsigned i = 3; i < 6; ++i) q_tn_(i) = q(i);
    for (unsigned i = 0; i < 6; ++i) q_l_(i) = q_r_(i) = q_tn_(i);
    q_l_(6) = q_r_(6) = q(6);
    q_l_(7) = q(7) + q(8) / 2;
    q_r_(7) = q(7) - q(8) / 2;
    KDL::Frame F_l, F_r, F_imu, F_head;
    if (fk_left_.JntToCart(q_l_, F_l) < 0 || fk_right_.JntToCart(q_r_, F_r) < 0 ||
        fk_imu_.JntToCart(q_tn_, F_imu) < 0 || fk_head_.JntToCart(q_tn_, F_head) < 0) {
      return false;
    }
    out.o_l = to_eigen(F_l.p);
    out.o_r = to_eigen(F_r.p);
    out.z_l = to_eigen(F_l.M.UnitZ());
    out.z_r = to_eigen(F_r.M.UnitZ());
    out.R_l = to_eigen(F_l.M);
    out.R_r = to_eigen(F_r.M);
    out.x_imu = to_eigen(F_imu.p);
    out.R_imu = to_eigen(F_imu.M);
    // Least squares on [z_l, -z_r] [a; b] = o_r - o_l, with dynamic-size Eigen.
    Eigen::MatrixXd A(3, 2);
    A.col(0) = out.z_l;
    A.col(1) = -out.z_r;
    const Eigen::VectorXd ab = A.colPivHouseholderQr().solve(Eigen::VectorXd(out.o_r - out.o_l));
    out.x_fp = 0.5 * (out.o_l + ab(0) * out.z_l + out.o_r + ab(1) * out.z_r);
    // J_TN: the head chain's Jacobian with its reference point moved to x_fp.
    if (jac_.JntToJac(q_tn_, J_) < 0) return false;
    J_.changeRefPoint(KDL::Vector(out.x_fp(0), out.x_fp(1), out.x_fp(2)) - F_head.p);
    out.J_TN_chain = J_.data;
    return true;
  }

 private:
  Tables t_;
  KDL::Chain head_, left_, right_, imu_;
  KDL::ChainFkSolverPos_recursive fk_head_, fk_left_, fk_right_, fk_imu_;
  KDL::ChainJntToJacSolver jac_;
  KDL::JntArray q_tn_, q_l_, q_r_;
  KDL::Jacobian J_;
};

}  // namespace gazestab::kin::test
