// What the bus tells the controller: joint positions (POSITION broadcasts), board states
// (STATUS broadcasts, GET_CONTROL_MODE replies) and the torso velocities another host commands (VELOCITY_MOVE frames to
// the torso boards). Pure and real-time safe; the transport that delivered the frames is unknown.
#pragma once

#include <array>
#include <cstdint>

#include "robot/robot_description.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "loop/encoder_plausibility.hpp"
#include "loop/stamp.hpp"

namespace gazestab::loop {

struct JointFeedback {
  std::array<double, kNumJoints> q_deg{};           ///< robot-part order
  std::array<std::int64_t, kNumJoints> q_stamp_ns{};  ///< when each accepted position arrived
  std::array<std::uint8_t, kNumJoints> mode{};      ///< control-mode byte from STATUS
  std::array<std::uint8_t, kNumJoints> fault{};     ///< fault flags from STATUS
  std::array<std::int64_t, kNumJoints> mode_stamp_ns{};  ///< when the mode last arrived
  std::array<bool, kNumJoints> status_seen{};
  std::array<double, kNumTorsoJoints> torso_cmd_deg_s{};  ///< commanded by another host
  std::array<std::int64_t, kNumTorsoJoints> torso_cmd_stamp_ns{};

  struct Counters {
    std::uint64_t positions = 0;       ///< POSITION broadcasts (rejected axes included)
    std::uint64_t statuses = 0;        ///< STATUS broadcasts and GET_CONTROL_MODE replies
    std::uint64_t torso_commands = 0;
    std::uint64_t other = 0;  ///< frames of no interest (replies, other boards' traffic)
  } counters;

  JointFeedback() {
    q_stamp_ns.fill(kNever);
    mode_stamp_ns.fill(kNever);
    torso_cmd_stamp_ns.fill(kNever);
  }
};

/// Updates `fb` from one received frame that arrived at `rx_ns` (monotonic); a position only
/// when `encoders` finds it plausible.
void apply_frame(const JointMap& map, EncoderPlausibility& encoders, const hal::CanFrame& frame,
                 std::int64_t rx_ns, JointFeedback& fb) noexcept;

/// True when every joint's position is younger than `timeout_ns`.
bool positions_fresh(const JointFeedback& fb, std::int64_t now_ns, std::int64_t timeout_ns) noexcept;

}  // namespace gazestab::loop
