// Forward and differential kinematics of the iCub torso, neck and stereo eyes: camera frames,
// fixation point, its Jacobians and the head IMU pose. Fixed-size Eigen only; no heap, no
// exceptions: everything here may run inside the real-time loop.
//
// Conventions (../shared/reference/icub-head-kinematics.md §0): standard DH links
// H_i = Rz(q_i + offset) Tz(D) Tx(A) Rx(alpha), chains H = H0 * H_1 ... H_N * HN (iKin), all
// results in the root frame (x backward, y right, z up), metres and radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>

#include "robot/robot_description.hpp"

namespace gazestab::kin {

/// Joint angles of torso and head in robot-part order (see gazestab::Joint): torso yaw, roll,
/// pitch; neck pitch, roll, yaw; eyes tilt, version, vergence. rad.
using JointVector = Eigen::Matrix<double, kNumJoints, 1>;
/// torso_chain_from_part[i] = robot-part index (0 yaw, 1 roll, 2 pitch) of torso chain link i.
using TorsoChainMap = std::array<std::uint8_t, kNumTorsoJoints>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix6x9d = Eigen::Matrix<double, 6, kNumJoints>;

/// Result of compute(). Every status leaves the outputs free of NaN.
enum class KinStatus : std::uint8_t {
  ok,                 ///< all outputs valid
  parallel_axes,      ///< optical axes (nearly) parallel: fixation-point outputs zeroed
  non_finite_joints,  ///< an input angle is NaN or infinite: every output zeroed
};

/// |(z_l . z_r)^2 - 1| (= sin^2 of the angle between the optical axes) below which the
/// fixation point is undefined. 1e-6 is ~0.057 deg of vergence, a fixation point ~70 m away.
inline constexpr double kParallelAxesTolerance = 1e-6;

namespace detail {
inline std::array<Eigen::Matrix4d, 7> identity_frames() {
  std::array<Eigen::Matrix4d, 7> frames;
  for (auto& H : frames) H.setIdentity();
  return frames;
}
}  // namespace detail

/// Preallocated workspace and outputs of compute() (the Pinocchio "Data"). All in the root frame.
struct HeadKinematicsData {
  /// oMi[k]: frame k of the torso+neck chain in the root frame; oMi[0] = H0, oMi[k] = H0 H_1..H_k.
  /// oMi[6] is the neck-yaw link frame (the head), the frame the eyes and x_fp are rigid with.
  std::array<Eigen::Matrix4d, 7> oMi = detail::identity_frames();
  Eigen::Matrix4d H_left = Eigen::Matrix4d::Identity();   ///< left camera frame
  Eigen::Matrix4d H_right = Eigen::Matrix4d::Identity();  ///< right camera frame
  Eigen::Matrix4d H_imu = Eigen::Matrix4d::Identity();    ///< IMU frame (H0 * 6 links * imu_HN)

  Eigen::Vector3d o_left = Eigen::Vector3d::Zero();   ///< left optical centre, m
  Eigen::Vector3d o_right = Eigen::Vector3d::Zero();  ///< right optical centre, m
  Eigen::Vector3d z_left = Eigen::Vector3d::Zero();   ///< left optical axis (unit)
  Eigen::Vector3d z_right = Eigen::Vector3d::Zero();  ///< right optical axis (unit)

  Eigen::Vector3d x_fp = Eigen::Vector3d::Zero();  ///< fixation point, m
  double tau_left = 0.0;   ///< x_fp's left foot is o_left + tau_left z_left, m
  double tau_right = 0.0;  ///< and its right foot o_right + tau_right z_right, m

  /// d x_fp / d (tilt, version, vergence), m/rad.
  Eigen::Matrix3d J_E = Eigen::Matrix3d::Zero();
  /// Angular velocity of the cyclopean eye frame per (tilt, version, vergence): columns tilt
  /// axis, pan axis, 0 (the two pans counter-rotate under vergence). [J_E; J_E_w] is the 6x3
  /// eye block of J_TNE (paper eq 13), rad/s per rad/s.
  Eigen::Matrix3d J_E_w = Eigen::Matrix3d::Zero();
  /// Geometric Jacobian [v; w] of x_fp taken as a point rigid with the head (frame oMi[6]), over
  /// torso yaw, roll, pitch, neck pitch, roll, yaw (robot-part order). Rows 0..2: m/rad.
  Matrix6d J_TN = Matrix6d::Zero();

  Eigen::Vector3d x_imu = Eigen::Vector3d::Zero();             ///< IMU origin, m
  Eigen::Matrix3d R_root_imu = Eigen::Matrix3d::Identity();    ///< IMU orientation in root

  /// The joint angles (robot-part order) every output was computed for and the status they
  /// gave, when frames_valid (compute_moved() reuses them; the angles are then finite).
  JointVector q_of_outputs = JointVector::Zero();
  KinStatus status_of_outputs = KinStatus::non_finite_joints;
  bool frames_valid = false;
};

/// sin and cos of `angle` together, for the joint angles: one reduction to [-pi/4, pi/4] and two
/// short polynomials (Cephes' sin/cos coefficients), within 3e-16 of std::sin / std::cos for
/// |angle| <= 1e5 (std::sin / std::cos beyond).
void sin_cos(double angle, double& sin_angle, double& cos_angle) noexcept;

/// One standard-DH link transform, H = Rz(q + offset) Tz(D) Tx(A) Rx(alpha).
/// \param[in]  link  DH parameters.
/// \param[in]  q     joint angle, rad.
/// \param[out] H     4x4 homogeneous transform of the link.
void dh_transform(const DhLink& link, double q, Eigen::Matrix4d& H) noexcept;

/// The chains prepared once for compute() (the Pinocchio "Model"): each link's constant part,
/// the twist alpha and the offset as cosines and sines, and how many of the IMU chain's leading
/// rows are the torso+neck chain's own (their frames are read off it instead of recomputed).
/// Built outside the loop; compute() then takes one sin/cos pair per joint.
class HeadKinematics {
 public:
  /// One DH link, H = Rz(q + offset) Tz(D) Tx(A) Rx(alpha), its constants evaluated.
  struct Link {
    double cos_offset = 1.0, sin_offset = 0.0;
    double A = 0.0, D = 0.0;
    double cos_alpha = 1.0, sin_alpha = 0.0;
  };

  HeadKinematics(const HeadKinematicsModel& model, const TorsoChainMap& torso_chain_from_part) noexcept;
  /// The chains and torso order of a loaded robot description.
  explicit HeadKinematics(const RobotDescription& robot) noexcept;

  const Eigen::Matrix4d& H0() const noexcept { return H0_; }
  /// Torso (chain order) then neck.
  const std::array<Link, 6>& torso_neck() const noexcept { return torso_neck_; }
  const std::array<Link, 2>& left_eye() const noexcept { return left_eye_; }
  const std::array<Link, 2>& right_eye() const noexcept { return right_eye_; }
  const Eigen::Matrix4d& eye_HN() const noexcept { return eye_HN_; }
  const std::array<Link, 6>& imu() const noexcept { return imu_; }
  const Eigen::Matrix4d& imu_HN() const noexcept { return imu_HN_; }
  /// The IMU chain's first imu_shared() rows equal the torso+neck chain's.
  std::size_t imu_shared() const noexcept { return imu_shared_; }
  /// The IMU chain's first imu_same_axes() rows turn as the torso+neck chain's (the same twist
  /// and offset; A and D may differ): its frames' axes are the torso+neck frames'.
  std::size_t imu_same_axes() const noexcept { return imu_same_axes_; }
  /// Both eyes' tilt rows turn alike: the tilt frames differ in their origins alone.
  bool eyes_share_tilt_axes() const noexcept { return eyes_share_tilt_axes_; }
  /// eye_HN is the identity: the camera frame is the pan frame.
  bool eye_HN_is_identity() const noexcept { return eye_HN_is_identity_; }
  const TorsoChainMap& torso_chain_from_part() const noexcept { return torso_chain_from_part_; }

 private:
  Eigen::Matrix4d H0_;
  std::array<Link, 6> torso_neck_{};
  std::array<Link, 2> left_eye_{};
  std::array<Link, 2> right_eye_{};
  Eigen::Matrix4d eye_HN_;
  std::array<Link, 6> imu_{};
  Eigen::Matrix4d imu_HN_;
  std::size_t imu_shared_ = 0;
  std::size_t imu_same_axes_ = 0;
  bool eyes_share_tilt_axes_ = false;
  bool eye_HN_is_identity_ = false;
  TorsoChainMap torso_chain_from_part_{};
};

/// Forward kinematics, both camera frames, the fixation point (paper eqs 2-4), its analytic eye
/// Jacobian J_E (eqs 7-12: chain rule through the geometric Jacobians of o_l, o_r and the
/// analytic Jacobians of z_l, z_r w.r.t. tilt and pans), J_TN and the IMU pose.
/// Pans: left = version + vergence/2, right = version - vergence/2 (eq 6).
/// \param[in]  kinematics             the prepared chains.
/// \param[in]  q_part_rad             joint angles, robot-part order, rad.
/// \param[out] data                   preallocated workspace and outputs.
/// \return ok, parallel_axes (x_fp, tau_*, J_E and the translational rows of J_TN zeroed; the
///         frames, J_E_w and the rotational rows of J_TN stay valid), or non_finite_joints
///         (all outputs zeroed, rotations identity).
KinStatus compute(const HeadKinematics& kinematics, const JointVector& q_part_rad,
                  HeadKinematicsData& data) noexcept;

/// compute() for a caller that computes the same `kinematics` into the same `data` every cycle
/// (the controller): every output is kept from the last call when all nine angles are bit for
/// bit those it computed them for, and the torso+neck frames, the IMU's pose and J_TN's
/// rotational rows when the torso and neck angles are (the encoders often have not moved in a
/// cycle); the same results as compute().
KinStatus compute_moved(const HeadKinematics& kinematics, const JointVector& q_part_rad,
                        HeadKinematicsData& data) noexcept;

/// compute() on chains prepared for this one call (off the loop: tools, tests).
KinStatus compute(const HeadKinematicsModel& model, const TorsoChainMap& torso_chain_from_part,
                  const JointVector& q_part_rad, HeadKinematicsData& data) noexcept;

/// compute() with the chains and torso order of a loaded robot description, prepared for this
/// one call (off the loop: tools, tests).
KinStatus compute(const RobotDescription& robot, const JointVector& q_part_rad,
                  HeadKinematicsData& data) noexcept;

/// The fixation point alone from two rays (eqs 3-4): the midpoint of their common perpendicular.
/// \param[out] x_fp  written only when the result is ok.
/// \return ok or parallel_axes.
KinStatus fixation_point(const Eigen::Vector3d& o_left, const Eigen::Vector3d& z_left,
                         const Eigen::Vector3d& o_right, const Eigen::Vector3d& z_right,
                         Eigen::Vector3d& x_fp) noexcept;

/// The full 6x9 J_TNE of eq 13, columns in robot-part order: [J_TN | [J_E; J_E_w]].
/// \param[out] J_TNE  6x9.
void assemble_J_TNE(const HeadKinematicsData& data, Matrix6x9d& J_TNE) noexcept;

/// Readable name of a status ("ok", "parallel optical axes", ...).
const char* to_string(KinStatus status) noexcept;

}  // namespace gazestab::kin
