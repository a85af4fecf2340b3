// The robot description: kinematics, joint limits and CAN layout of the iCub torso and head, as
// fixed-size structures (the data model only; src/config/robot_loader.hpp fills it from
// config/robots/*.toml at start).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <optional>
#include <string_view>

#include "icub_can/joint_can.hpp"

namespace gazestab {

/// The nine joints that move the fixation point, in robot-part order:
/// torso part (yaw, roll, pitch) then head part (neck pitch, roll, yaw, eyes tilt, version, vergence).
enum class Joint : std::uint8_t {
  torso_yaw, torso_roll, torso_pitch,
  neck_pitch, neck_roll, neck_yaw,
  eyes_tilt, eyes_version, eyes_vergence,
};
inline constexpr int kNumJoints = 9;
inline constexpr int kNumTorsoJoints = 3;
inline constexpr int kNumHeadJoints = 6;
inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "torso_yaw",  "torso_roll", "torso_pitch",  "neck_pitch",   "neck_roll",
    "neck_yaw",   "eyes_tilt",  "eyes_version", "eyes_vergence"};

constexpr int index(Joint j) { return static_cast<int>(j); }
constexpr std::string_view name(Joint j) { return kJointNames[static_cast<std::size_t>(j)]; }
/// "eyes_version" -> Joint::eyes_version.
constexpr std::optional<Joint> joint_from_name(std::string_view text) {
  for (int j = 0; j < kNumJoints; ++j) {
    if (kJointNames[static_cast<std::size_t>(j)] == text) return static_cast<Joint>(j);
  }
  return std::nullopt;
}

/// One standard-DH link: H = Rz(q + offset) Tz(D) Tx(A) Rx(alpha). Metres and radians.
struct DhLink {
  double A = 0.0;
  double D = 0.0;
  double alpha = 0.0;
  double offset = 0.0;
  double min = 0.0;  ///< iKin's default bound, rad (informative; limits below are the robot's)
  double max = 0.0;
};

/// Kinematic chains in chain order (root to tip), each starting at H0.
struct HeadKinematicsModel {
  Eigen::Matrix4d H0 = Eigen::Matrix4d::Identity();
  std::array<DhLink, 3> torso{};      ///< torso pitch, roll, yaw
  std::array<DhLink, 3> neck{};       ///< neck pitch, roll, yaw
  std::array<DhLink, 2> left_eye{};   ///< eyes tilt, left pan (= version + vergence/2)
  std::array<DhLink, 2> right_eye{};  ///< eyes tilt, right pan (= version - vergence/2)
  Eigen::Matrix4d eye_HN = Eigen::Matrix4d::Identity();
  std::array<DhLink, 6> imu{};        ///< torso 3 + neck 3 of iCubInertialSensor
  Eigen::Matrix4d imu_HN = Eigen::Matrix4d::Identity();
};

struct JointSpec {
  double min_deg = 0.0;  ///< position limits of the robot, deg
  double max_deg = 0.0;
  /// The fastest the joint can move, deg/s (an upper bound for the encoder plausibility check,
  /// loop/encoder_plausibility.hpp; not a control limit: those are the stabilizer's settings).
  double max_vel_deg_s = 0.0;
  icub_can::JointCan can{};
};

struct BoardSpec {
  std::uint8_t address = 0;
  std::array<char, 16> firmware{};  ///< e.g. "MC4", "2BLLDC" (informative)
  std::uint16_t position_period_ms = 5;
};
inline constexpr int kMaxBoards = 8;

struct RobotDescription {
  std::array<char, 32> name{};
  HeadKinematicsModel kin{};
  /// torso_chain_from_part[i] = part index (0 yaw, 1 roll, 2 pitch) of chain link i.
  std::array<std::uint8_t, kNumTorsoJoints> torso_chain_from_part{2, 1, 0};
  std::array<JointSpec, kNumJoints> joints{};  ///< robot-part order, see Joint
  std::uint32_t can_bitrate = 1000000;
  std::array<BoardSpec, kMaxBoards> boards{};
  int num_boards = 0;

  const JointSpec& joint(Joint j) const { return joints[static_cast<std::size_t>(index(j))]; }
};


}  // namespace gazestab
