// Joint <-> CAN (address, axis), built once from the robot description: how the control path
// finds the joint a frame speaks of and the layout of the joint it commands.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "icub_can/icub_can_codec.hpp"
#include "robot/robot_description.hpp"

namespace gazestab {

class JointMap {
 public:
  /// Built once at start-up (no heap); lookups are real-time safe.
  explicit JointMap(const RobotDescription& robot) {
    for (auto& row : joint_at_) row.fill(kNone);
    for (int j = 0; j < kNumJoints; ++j) {
      const icub_can::JointCan& c = robot.joints[static_cast<std::size_t>(j)].can;
      can_[static_cast<std::size_t>(j)] = c;
      if (c.address < icub_can::NUM_ADDRESSES && c.axis < icub_can::AXES_PER_ADDRESS) {
        joint_at_[c.address][c.axis] = static_cast<std::int8_t>(j);
      }
    }
  }
  std::optional<Joint> joint_at(icub_can::AxisAddress a) const {
    if (a.address >= icub_can::NUM_ADDRESSES || a.axis >= icub_can::AXES_PER_ADDRESS) return std::nullopt;
    const std::int8_t j = joint_at_[a.address][a.axis];
    if (j == kNone) return std::nullopt;
    return static_cast<Joint>(j);
  }
  const icub_can::JointCan& can(Joint j) const { return can_[static_cast<std::size_t>(index(j))]; }
  icub_can::AxisAddress address_of(Joint j) const { return icub_can::axis_address(can(j)); }

 private:
  static constexpr std::int8_t kNone = -1;
  std::array<std::array<std::int8_t, icub_can::AXES_PER_ADDRESS>, icub_can::NUM_ADDRESSES> joint_at_{};
  std::array<icub_can::JointCan, kNumJoints> can_{};
};

}  // namespace gazestab
