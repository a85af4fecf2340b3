// Helpers shared by the estimation and stabilization tests: robot descriptions, poses, finite
// differences of the kinematics.
#pragma once

#include <Eigen/Geometry>
#include <numbers>
#include <random>
#include <string>

#include "config/robot_loader.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;

inline const RobotDescription& robot_v2() {
  static const RobotDescription r =
      load_robot_description(std::string(GAZESTAB_SOURCE_DIR) + "/config/robots/icub-v2.toml");
  return r;
}
inline const RobotDescription& robot_v1() {
  static const RobotDescription r =
      load_robot_description(std::string(GAZESTAB_SOURCE_DIR) + "/config/robots/icub-v1.toml");
  return r;
}

/// Joint vector from degrees, robot-part order.
inline kin::JointVector q_deg(double ty, double tr, double tp, double np, double nr, double ny,
                              double tilt, double version, double vergence) {
  kin::JointVector q;
  q << ty, tr, tp, np, nr, ny, tilt, version, vergence;
  return q * kDeg;
}

/// A random pose inside the limits shrunk by `inset_deg`, vergence in [min_vergence, 30] deg.
inline kin::JointVector random_pose(const RobotDescription& r, std::mt19937_64& rng,
                                    double inset_deg = 5.0, double min_vergence_deg = 5.0) {
  kin::JointVector q;
  for (int j = 0; j < kNumJoints; ++j) {
    const JointSpec& s = r.joints[static_cast<std::size_t>(j)];
    double lo = s.min_deg + inset_deg;
    double hi = s.max_deg - inset_deg;
    if (j == index(Joint::eyes_vergence)) {
      lo = std::max(lo, min_vergence_deg);
      hi = std::min(hi, 30.0);
    }
    q(j) = std::uniform_real_distribution<double>(lo, hi)(rng) * kDeg;
  }
  return q;
}

/// A joint velocity with only the torso (only the neck) moving, robot-part order.
inline kin::JointVector torso_only(const Eigen::Vector3d& q_T_dot) {
  kin::JointVector q_dot = kin::JointVector::Zero();
  q_dot.head<3>() = q_T_dot;
  return q_dot;
}
inline kin::JointVector neck_only(const Eigen::Vector3d& q_N_dot) {
  kin::JointVector q_dot = kin::JointVector::Zero();
  q_dot.segment<3>(3) = q_N_dot;
  return q_dot;
}

inline kin::HeadKinematicsData compute_ok(const RobotDescription& r, const kin::JointVector& q) {
  kin::HeadKinematicsData d;
  const kin::KinStatus s = kin::compute(r, q, d);
  if (s != kin::KinStatus::ok) std::abort();
  return d;
}

/// vee(R^T dR): body angular velocity from a rotation derivative.
inline Eigen::Vector3d vee(const Eigen::Matrix3d& S) {
  return Eigen::Vector3d(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) / 2.0;
}

/// Central differences along q_dot: x_fp velocity, head (oMi[6]) angular velocity in root,
/// IMU origin velocity and the gyro reading (angular velocity in the IMU sensor frame).
struct FiniteDifference {
  Eigen::Vector3d x_fp_dot, w_head, x_imu_dot, w_S;
};
inline FiniteDifference finite_difference(const RobotDescription& r, const kin::JointVector& q,
                                          const kin::JointVector& q_dot, double h = 1e-6) {
  const kin::HeadKinematicsData p = compute_ok(r, q + h * q_dot);
  const kin::HeadKinematicsData m = compute_ok(r, q - h * q_dot);
  const kin::HeadKinematicsData c = compute_ok(r, q);
  FiniteDifference fd;
  fd.x_fp_dot = (p.x_fp - m.x_fp) / (2 * h);
  const Eigen::Matrix3d R_head = c.oMi[6].topLeftCorner<3, 3>();
  const Eigen::Matrix3d dR_head =
      (p.oMi[6].topLeftCorner<3, 3>() - m.oMi[6].topLeftCorner<3, 3>()) / (2 * h);
  fd.w_head = R_head * vee(R_head.transpose() * dR_head);
  fd.x_imu_dot = (p.x_imu - m.x_imu) / (2 * h);
  fd.w_S = vee(c.R_root_imu.transpose() * (p.R_root_imu - m.R_root_imu) / (2 * h));
  return fd;
}

}  // namespace gazestab::test
