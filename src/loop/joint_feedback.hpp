// What the bus tells the controller: joint positions (POSITION broadcasts), board states
// (STATUS broadcasts, GET_CONTROL_MODE replies, GET_FIRMWARE_VERSION replies), the torso
// velocities another host commands (VELOCITY_MOVE frames to the torso boards) and commands
// another host sends to our head joints (VELOCITY_MOVE or SET_CONTROL_MODE to a head joint: our
// own frames are not received back, SocketCAN's CAN_RAW_RECV_OWN_MSGS is off, so any such frame
// came from someone else). Pure and real-time safe; the transport that delivered the frames is
// unknown.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "robot/robot_description.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "loop/encoder_plausibility.hpp"
#include "loop/stamp.hpp"

namespace gazestab::loop {

/// The head's joint groups another host can command: the neck (pitch, roll, yaw), the eyes.
enum class HeadGroup : std::uint8_t { neck, eyes };
inline constexpr int kNumHeadGroups = 2;
/// The group of a head joint (head joint index 0..5).
constexpr HeadGroup head_group(int head_joint) noexcept {
  return head_joint < 3 ? HeadGroup::neck : HeadGroup::eyes;
}
const char* to_string(HeadGroup group) noexcept;

/// The latest command another host sent to a head joint group.
struct ForeignCommand {
  std::int64_t stamp_ns = kNever;  ///< its receive time
  std::uint8_t joint = 0;          ///< robot-part index of the joint it addressed
  std::uint8_t command = 0;        ///< VELOCITY_MOVE or SET_CONTROL_MODE (protocol id)
};

struct JointFeedback {
  std::array<double, kNumJoints> q_deg{};           ///< robot-part order
  std::array<std::int64_t, kNumJoints> q_stamp_ns{};  ///< when each accepted position arrived
  std::array<std::int32_t, kNumJoints> q_ticks{};     ///< the POSITION ticks q_deg was read from
  /// When any position of the joint arrived, accepted or rejected: its board is alive (a board
  /// whose positions are rejected is not silent, and re-enabling it cannot help).
  std::array<std::int64_t, kNumJoints> position_rx_ns{};
  std::array<std::uint8_t, kNumJoints> mode{};      ///< control-mode byte from STATUS
  std::array<std::uint8_t, kNumJoints> fault{};     ///< fault flags from STATUS
  std::array<std::int64_t, kNumJoints> mode_stamp_ns{};  ///< when the mode last arrived
  std::array<bool, kNumJoints> status_seen{};
  std::array<double, kNumTorsoJoints> torso_cmd_deg_s{};  ///< commanded by another host
  std::array<double, kNumTorsoJoints> torso_cmd_accel_deg_s2{};  ///< its ramp; 0 = none given
  std::array<std::int64_t, kNumTorsoJoints> torso_cmd_stamp_ns{};
  std::array<std::int64_t, kNumJoints> firmware_stamp_ns{};  ///< last GET_FIRMWARE_VERSION reply
  std::array<ForeignCommand, kNumHeadGroups> foreign{};  ///< by HeadGroup

  struct Counters {
    std::uint64_t positions = 0;       ///< POSITION broadcasts (rejected axes included)
    std::uint64_t statuses = 0;        ///< STATUS broadcasts and GET_CONTROL_MODE replies
    std::uint64_t torso_commands = 0;
    std::uint64_t firmware_replies = 0;  ///< GET_FIRMWARE_VERSION replies of our joints' boards
    std::uint64_t foreign_commands = 0;  ///< VELOCITY_MOVE / SET_CONTROL_MODE to a head joint from elsewhere
    std::uint64_t other = 0;  ///< frames of no interest (replies, other boards' traffic)
  } counters;

  JointFeedback() {
    q_stamp_ns.fill(kNever);
    position_rx_ns.fill(kNever);
    mode_stamp_ns.fill(kNever);
    torso_cmd_stamp_ns.fill(kNever);
    firmware_stamp_ns.fill(kNever);
  }
};

/// Reads each received frame into a JointFeedback from a table indexed by its CAN ID, built once
/// from the joint map: the decoder the ID calls for (icub_can::frame_kind) and the joints of the
/// boards it names, so a frame is decoded once instead of by each decoder in turn.
class FrameDecoder {
 public:
  /// Builds the table (no heap). Not real-time: construction.
  explicit FrameDecoder(const JointMap& map) noexcept;

  /// Updates `fb` from one received frame that arrived at `rx_ns` (monotonic); a position only
  /// when `encoders` finds it plausible. Real-time safe.
  void apply(const hal::CanFrame& frame, std::int64_t rx_ns, EncoderPlausibility& encoders,
             JointFeedback& fb) const noexcept;
  /// apply() of each frame of a cycle's batch in order, each at its own rx_time_ns (the caller
  /// made the stamps usable): one call a batch instead of two a frame. Real-time safe.
  void apply(std::span<const hal::CanFrame> frames, EncoderPlausibility& encoders,
             JointFeedback& fb) const noexcept;

 private:
  static constexpr std::int8_t kNone = -1;
  /// Classes 0 (polling) and 1 (periodic) of the 11-bit IDs: every other ID is of no interest.
  static constexpr std::uint32_t kRoutedIds = 0x200;
  /// What frames of one ID are and whose joints they speak of (index(Joint), kNone: not ours).
  struct Route {
    icub_can::FrameKind kind = icub_can::FrameKind::other;
    std::array<std::int8_t, 2> source{kNone, kNone};  ///< by axis, at the ID's source address
    std::array<std::int8_t, 2> dest{kNone, kNone};    ///< by axis, at a polling ID's destination
  };

  /// Inlined into the batch's loop (most frames are POSITION broadcasts): no call a frame.
  [[gnu::always_inline]] inline void apply_position(const Route& r, const hal::CanFrame& f,
                                                    EncoderPlausibility& encoders,
                                                    JointFeedback& fb) const noexcept;
  bool apply_polling(const Route& r, const hal::CanFrame& f, JointFeedback& fb) const noexcept;
  bool apply_command(const Route& r, const icub_can::PollingHeader& m, const hal::CanFrame& f,
                     std::int64_t rx_ns, JointFeedback& fb) const noexcept;

  std::array<Route, kRoutedIds> routes_{};
  std::array<icub_can::JointCan, kNumJoints> can_{};
  /// icub_can::velocity_factor and accel_factor of the torso joints, for their commands.
  std::array<double, kNumTorsoJoints> torso_velocity_factor_{};
  std::array<double, kNumTorsoJoints> torso_accel_factor_{};
};

/// True when every joint's position is younger than `timeout_ns`.
bool positions_fresh(const JointFeedback& fb, std::int64_t now_ns, std::int64_t timeout_ns) noexcept;

}  // namespace gazestab::loop
