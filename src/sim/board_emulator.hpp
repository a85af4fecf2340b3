// Emulation of the iCub head and torso motor boards (MC4 "4DC", 2BLLDC, 2BLL) as their DSP
// firmware behaves on the CAN bus, for the mock (gazestab-boards) and the simulated head.
// Pure logic: frames in, frames out, one step_1ms() per firmware control period. No sockets,
// no clock, no heap after construction, no exceptions; receive() and step_1ms() are real-time safe.
//
// What is emulated (icub-can-protocol.md §2-§5):
//  * per axis: control mode (idle, position, velocity, direct, mixed, impedance_*; SET_CONTROL_MODE
//    with DLC 2; from hwFault only forceIdle; a mode change zeroes the velocity references);
//  * VELOCITY_MOVE, accepted only in velocity/mixed/impedance_vel: each 1 ms desired_vel moves
//    toward set_vel by at most set_acc (2^-shift ticks/ms per ms); position += desired_vel >> shift
//    with the fractional remainder kept; SET_VEL_SHIFT (0..16), STOP_TRAJECTORY;
//  * the velocity watchdog: no VELOCITY_MOVE for more than SET_VEL_TIMEOUT ms -> abrupt stop;
//  * position limits (robot description, or SET_MIN/MAX_POSITION): velocity zeroed at the limit;
//  * SET_COMMAND_POSITION in direct mode: the joint jumps to the (clamped) target;
//  * GET_FIRMWARE_VERSION answered (protocol 1.6 handshake), GET_CONTROL_MODE answered;
//  * broadcasts: POSITION every position_period_ms at slot 0 (int32 ticks), STATUS at slot 2 when
//    a mode or fault changed and every 5000 ms; SET_BCAST_POLICY selects them (bit type-1);
//  * a power cycle on demand (reset()): every board silent for a while, then back at power-on
//    (idle, protocol ack lost, broadcast policy, velocity shift and timeout as at start-up),
//    the joints where they were.
// Not emulated: POSITION_MOVE trajectories, PID gains and the enable preconditions (PID received,
// calibration), coupled enabling of the eyes/neck pairs, the MC4 broadcast-mask quirk, the
// VELOCITY/PID/CURRENT broadcasts, dynamics (the joint follows desired exactly).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "robot/robot_description.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"

namespace gazestab::boards {

struct EmulatorOptions {
  std::array<double, kNumJoints> home_deg{};  ///< start pose, joint degrees (robot-part order)
  /// true: firmware power-on defaults (vel shift 4, timeout 2000 ms); false: as configured by
  /// CanBusMotionControl::open() from the robot description (its vel_shift, timeout 100 ms).
  bool firmware_defaults = false;
  std::uint32_t bcast_mask = icub_can::BCAST_HEAD_DEFAULT;
  /// Refuse leaving idle until GET_FIRMWARE_VERSION 1.x (x <= 6) was received (_can_protocol_ack).
  bool require_protocol_ack = false;
};

/// Frames the emulator ignored or refused, by reason.
struct EmulatorCounters {
  std::uint32_t received = 0;         ///< polling frames addressed to an emulated board
  std::uint32_t bad_dlc = 0;          ///< known command with the wrong DLC
  std::uint32_t refused_mode = 0;     ///< command not allowed in the axis' control mode
  std::uint32_t unsupported = 0;      ///< command not emulated (counted, otherwise ignored)
  std::uint32_t outputs_dropped = 0;  ///< output queue full
  std::uint32_t while_off = 0;        ///< frames to a board that was off (a reset's silence)
  std::uint32_t resets = 0;           ///< reset() calls
};

class BoardEmulator {
 public:
  static constexpr std::size_t kMaxOutputs = 128;

  /// Emulates every board of robot.boards. Not real-time safe (start-up).
  explicit BoardEmulator(const RobotDescription& robot, const EmulatorOptions& options = {});

  /// A frame seen on the bus. Polling commands to an emulated address are executed at once;
  /// replies are queued in outputs(). Other frames are ignored.
  void receive(const hal::CanFrame& frame);
  /// One firmware control period (1 ms) on every board: ramp, integrate, watchdog, limits,
  /// broadcasts (queued in outputs()).
  void step_1ms();

  /// Frames the boards sent since the last clear_outputs(), in order.
  std::span<const hal::CanFrame> outputs() const { return {outputs_.data(), num_outputs_}; }
  void clear_outputs() { num_outputs_ = 0; }

  /// True joint state (not quantised to ticks): degrees, deg/s, mode.
  double position_deg(Joint j) const;
  double velocity_deg_s(Joint j) const;
  icub_can::ControlMode mode(Joint j) const;
  /// The axis' velocity shift (SET_VEL_SHIFT, or the power-on default).
  std::uint16_t vel_shift(Joint j) const { return axis_of(j).vel_shift; }
  /// Moves a joint (e.g. the simulated torso driven from elsewhere); clamped to its limits.
  void set_position_deg(Joint j, double deg);
  /// Power-cycles every board: no frame in or out for `silence_ms` (the joints hold still), then
  /// back as after power-on: idle, velocity references zero, the protocol ack needed again (with
  /// require_protocol_ack), the broadcast policy of the options, and the velocity shift and
  /// timeout of `firmware_defaults` (true: shift 4, 2000 ms; false: as configured at start-up).
  /// The positions are kept (absolute encoders); so are the position limits (the emulator takes
  /// them from the robot description, not from the host). Real-time safe.
  void reset(bool firmware_defaults, std::uint32_t silence_ms = 0);
  /// True while the boards are off (the silence of a reset).
  bool off() const;

  std::uint64_t time_ms() const { return time_ms_; }
  const EmulatorCounters& counters() const { return counters_; }

 private:
  struct Axis {
    icub_can::ControlMode mode = icub_can::ControlMode::idle;
    std::int32_t position = 0;     ///< ticks
    std::int32_t frac = 0;         ///< sub-tick remainder, 2^-shift ticks, in [0, 2^shift)
    std::int32_t desired_vel = 0;  ///< 2^-shift ticks/ms
    std::int32_t set_vel = 0;
    std::int32_t set_acc = 0;
    std::uint16_t vel_shift = 0;
    std::uint16_t config_vel_shift = 8;  ///< the shift CanBusMotionControl::open() sets
    std::int32_t vel_timeout_ms = 0;
    std::int32_t vel_counter = 0;  ///< ms since the last VELOCITY_MOVE
    std::int32_t min_ticks = 0;
    std::int32_t max_ticks = 0;
  };
  struct Board {
    std::uint8_t address = 0;
    std::uint16_t period_ms = 5;
    std::uint16_t slot = 0;
    std::uint32_t status_age_ms = 0;
    bool status_sent = false;
    std::array<icub_can::AxisStatus, 2> last_status{};
    std::uint32_t bcast_mask = 0;
    bool protocol_ack = false;
    icub_can::FirmwareVersion version{};
    std::array<Axis, 2> axes{};
    std::uint32_t off_ms = 0;  ///< > 0: powered off (a reset's silence), ms left
  };
  static constexpr std::int8_t kNoBoard = -1;

  Board* board_at(std::uint8_t address);
  Axis& axis_of(Joint j);
  const Axis& axis_of(Joint j) const;
  void execute(Board& b, const icub_can::PollingMessage& m, std::uint8_t dlc);
  void set_control_mode(Board& b, Axis& a, std::uint8_t mode);
  void velocity_move(Axis& a, std::int16_t speed, std::int16_t accel);
  void set_vel_shift(Axis& a, std::uint16_t shift);
  void answer_firmware_version(Board& b, const icub_can::PollingMessage& m);
  static void step_axis(Axis& a);
  void power_on(Board& b, bool firmware_defaults) const;
  void broadcast(Board& b);
  void push(const hal::CanFrame& f);

  JointMap map_;
  std::array<Board, kMaxBoards> boards_{};
  std::size_t num_boards_ = 0;
  std::array<std::int8_t, icub_can::NUM_ADDRESSES> board_index_{};
  std::array<hal::CanFrame, kMaxOutputs> outputs_{};
  std::size_t num_outputs_ = 0;
  std::uint64_t time_ms_ = 0;
  EmulatorOptions options_;
  EmulatorCounters counters_{};
};

}  // namespace gazestab::boards
