#include "icub_can/icub_can_codec.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gazestab::icub_can {
namespace {

// ---- little-endian field access over the 8 data bytes ----------------------------------------------
void put_u16(CanFrame& f, std::size_t at, std::uint16_t v) {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(CanFrame& f, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
}

/// 2^vel_shift.
double scale(const JointCan& c) {
  return c.vel_shift < 64 ? static_cast<double>(std::uint64_t{1} << c.vel_shift)
                          : std::ldexp(1.0, c.vel_shift);
}

CanFrame polling(AxisAddress a, Cmd cmd, std::uint8_t dlc) {
  CanFrame f;
  f.id = polling_id(HOST_ADDRESS, a.address);
  f.dlc = dlc;
  f.data[0] = data0(cmd, a.axis);
  return f;
}
CanFrame polling_u16(AxisAddress a, Cmd cmd, std::uint16_t v) {
  CanFrame f = polling(a, cmd, 3);
  put_u16(f, 1, v);
  return f;
}
CanFrame polling_u32(AxisAddress a, Cmd cmd, std::uint32_t v) {
  CanFrame f = polling(a, cmd, 5);
  put_u32(f, 1, v);
  return f;
}
/// Reply header (firmware PREPARE_HEADER): class 0, source = board, dest = requester.
CanFrame reply(AxisAddress from, std::uint8_t to, Cmd cmd, std::uint8_t dlc) {
  CanFrame f;
  f.id = polling_id(from.address, to);
  f.dlc = dlc;
  f.data[0] = data0(cmd, from.axis);
  return f;
}

struct NamedCmd {
  Cmd cmd;
  std::string_view name;
};
constexpr NamedCmd kCommandNames[] = {
    {Cmd::NO_MESSAGE, "NO_MESSAGE"}, {Cmd::CALIBRATE_ENCODER, "CALIBRATE_ENCODER"},
    {Cmd::GET_CONTROL_MODE, "GET_CONTROL_MODE"}, {Cmd::MOTION_DONE, "MOTION_DONE"},
    {Cmd::SET_CONTROL_MODE, "SET_CONTROL_MODE"}, {Cmd::SET_SPEED_ESTIM_SHIFT, "SET_SPEED_ESTIM_SHIFT"},
    {Cmd::GET_ENCODER_POSITION, "GET_ENCODER_POSITION"}, {Cmd::SET_DESIRED_POSITION, "SET_DESIRED_POSITION"},
    {Cmd::GET_DESIRED_POSITION, "GET_DESIRED_POSITION"}, {Cmd::SET_DESIRED_VELOCITY, "SET_DESIRED_VELOCITY"},
    {Cmd::GET_DESIRED_VELOCITY, "GET_DESIRED_VELOCITY"}, {Cmd::SET_DESIRED_ACCELER, "SET_DESIRED_ACCELER"},
    {Cmd::GET_DESIRED_ACCELER, "GET_DESIRED_ACCELER"}, {Cmd::POSITION_MOVE, "POSITION_MOVE"},
    {Cmd::VELOCITY_MOVE, "VELOCITY_MOVE"}, {Cmd::SET_ENCODER_POSITION, "SET_ENCODER_POSITION"},
    {Cmd::STOP_TRAJECTORY, "STOP_TRAJECTORY"}, {Cmd::SET_PWM_LIMIT, "SET_PWM_LIMIT"},
    {Cmd::GET_PWM_LIMIT, "GET_PWM_LIMIT"}, {Cmd::GET_PID_ERROR, "GET_PID_ERROR"},
    {Cmd::GET_VELOCITY_MOVE_REF, "GET_VELOCITY_MOVE_REF"}, {Cmd::GET_ERROR_STATUS, "GET_ERROR_STATUS"},
    {Cmd::GET_ENCODER_VELOCITY, "GET_ENCODER_VELOCITY"}, {Cmd::SET_COMMAND_POSITION, "SET_COMMAND_POSITION"},
    {Cmd::GET_PID_OUTPUT, "GET_PID_OUTPUT"}, {Cmd::SET_MIN_POSITION, "SET_MIN_POSITION"},
    {Cmd::GET_MIN_POSITION, "GET_MIN_POSITION"}, {Cmd::SET_MAX_POSITION, "SET_MAX_POSITION"},
    {Cmd::GET_MAX_POSITION, "GET_MAX_POSITION"}, {Cmd::SET_MAX_VELOCITY, "SET_MAX_VELOCITY"},
    {Cmd::GET_MAX_VELOCITY, "GET_MAX_VELOCITY"}, {Cmd::SET_CURRENT_LIMIT, "SET_CURRENT_LIMIT"},
    {Cmd::SET_BCAST_POLICY, "SET_BCAST_POLICY"}, {Cmd::SET_VEL_SHIFT, "SET_VEL_SHIFT"},
    {Cmd::SET_POS_PID, "SET_POS_PID"}, {Cmd::GET_POS_PID, "GET_POS_PID"},
    {Cmd::SET_POS_PIDLIMITS, "SET_POS_PIDLIMITS"}, {Cmd::GET_POS_PIDLIMITS, "GET_POS_PIDLIMITS"},
    {Cmd::SET_VEL_TIMEOUT, "SET_VEL_TIMEOUT"}, {Cmd::GET_FIRMWARE_VERSION, "GET_FIRMWARE_VERSION"},
    {Cmd::SET_INTERACTION_MODE, "SET_INTERACTION_MODE"}, {Cmd::GET_INTERACTION_MODE, "GET_INTERACTION_MODE"},
};

struct NamedMode {
  ControlMode mode;
  std::string_view name;
};
constexpr NamedMode kModeNames[] = {
    {ControlMode::idle, "idle"}, {ControlMode::position, "position"}, {ControlMode::velocity, "velocity"},
    {ControlMode::torque, "torque"}, {ControlMode::impedance_pos, "impedance_pos"},
    {ControlMode::impedance_vel, "impedance_vel"}, {ControlMode::current, "current"},
    {ControlMode::mixed, "mixed"}, {ControlMode::direct, "direct"}, {ControlMode::forceIdle, "forceIdle"},
    {ControlMode::speed_voltage, "speed_voltage"}, {ControlMode::speed_current, "speed_current"},
    {ControlMode::openloop, "openloop"}, {ControlMode::calibration, "calibration"},
    {ControlMode::hwFault, "hwFault"}, {ControlMode::notConfigured, "notConfigured"},
    {ControlMode::configured, "configured"}, {ControlMode::no_request, "no_request"},
    {ControlMode::unknownError, "unknownError"},
};

}  // namespace

// ---- units -------------------------------------------------------------------------------------------
std::int32_t deg_to_ticks(double deg, const JointCan& c) {
  return detail::saturate_round<std::int32_t>((deg + c.zero_deg) * c.encoder);
}

double velocity_factor(const JointCan& c) { return c.encoder * scale(c); }
std::int16_t velocity_to_can(double deg_per_s, const JointCan& c) {
  return velocity_to_can(deg_per_s, velocity_factor(c));
}
double velocity_from_can(double v_can, const JointCan& c) {
  return velocity_from_can(v_can, velocity_factor(c));
}
double accel_factor(const JointCan& c) { return std::fabs(c.encoder) * scale(c); }
double accel_from_can(double a_can, const JointCan& c) { return accel_from_can(a_can, accel_factor(c)); }
std::int16_t accel_to_can(double deg_per_s2, const JointCan& c) {
  const auto a = detail::saturate_round<std::int16_t>(deg_per_s2 * accel_factor(c) / 1e6);
  return std::max<std::int16_t>(1, a);
}

// ---- host -> board -----------------------------------------------------------------------------------
CanFrame encode_set_control_mode(AxisAddress a, ControlMode mode) {
  CanFrame f = polling(a, Cmd::SET_CONTROL_MODE, DLC_SET_CONTROL_MODE);
  f.data[1] = static_cast<std::uint8_t>(mode);
  return f;
}
CanFrame encode_velocity_move(AxisAddress a, std::int16_t speed, std::int16_t accel) {
  CanFrame f = polling(a, Cmd::VELOCITY_MOVE, DLC_VELOCITY_MOVE);
  set_velocity_move_speed(f, speed);
  put_u16(f, 3, static_cast<std::uint16_t>(accel));
  return f;
}
CanFrame encode_set_vel_shift(AxisAddress a, std::uint16_t shift) {
  return polling_u16(a, Cmd::SET_VEL_SHIFT, shift);
}
CanFrame encode_set_vel_timeout(AxisAddress a, std::int16_t timeout_ms) {
  return polling_u16(a, Cmd::SET_VEL_TIMEOUT, static_cast<std::uint16_t>(timeout_ms));
}
CanFrame encode_set_bcast_policy(AxisAddress a, std::uint32_t mask) {
  return polling_u32(a, Cmd::SET_BCAST_POLICY, mask);
}
CanFrame encode_set_min_position(AxisAddress a, std::int32_t ticks) {
  return polling_u32(a, Cmd::SET_MIN_POSITION, static_cast<std::uint32_t>(ticks));
}
CanFrame encode_stop_trajectory(AxisAddress a) { return polling(a, Cmd::STOP_TRAJECTORY, DLC_STOP_TRAJECTORY); }
CanFrame encode_get_control_mode(AxisAddress a) { return polling(a, Cmd::GET_CONTROL_MODE, DLC_GET_CONTROL_MODE); }
CanFrame encode_get_firmware_version(AxisAddress a, std::uint8_t major, std::uint8_t minor) {
  CanFrame f = polling(a, Cmd::GET_FIRMWARE_VERSION, DLC_GET_FIRMWARE_VERSION);
  f.data[1] = major;
  f.data[2] = minor;
  return f;
}
CanFrame velocity_move(const JointCan& c, double deg_per_s, double accel_deg_per_s2) {
  return encode_velocity_move(axis_address(c), velocity_to_can(deg_per_s, c),
                              accel_to_can(accel_deg_per_s2, c));
}

// ---- polling decoder -----------------------------------------------------------------------------
std::string_view command_name(std::uint8_t cmd) {
  for (const auto& n : kCommandNames) {
    if (static_cast<std::uint8_t>(n.cmd) == cmd) return n.name;
  }
  return {};
}
std::string_view control_mode_name(std::uint8_t mode) {
  for (const auto& n : kModeNames) {
    if (static_cast<std::uint8_t>(n.mode) == mode) return n.name;
  }
  return {};
}
std::optional<ControlMode> control_mode_from_name(std::string_view name) {
  for (const auto& n : kModeNames) {
    if (n.name == name) return n.mode;
  }
  return std::nullopt;
}

// ---- replies -------------------------------------------------------------------------------------
CanFrame encode_firmware_version_reply(AxisAddress from, std::uint8_t to, const FirmwareVersion& v) {
  CanFrame f = reply(from, to, Cmd::GET_FIRMWARE_VERSION, DLC_FIRMWARE_VERSION_REPLY);
  f.data[1] = v.board_type;
  f.data[2] = v.fw_major;
  f.data[3] = v.fw_version;
  f.data[4] = v.build;
  f.data[5] = v.proto_major;
  f.data[6] = v.proto_minor;
  f.data[7] = v.ack ? 1 : 0;
  return f;
}
std::optional<FirmwareVersion> decode_firmware_version_reply(const CanFrame& f) {
  const auto m = decode_polling(f);
  if (!m || !m->is(Cmd::GET_FIRMWARE_VERSION) || f.dlc != DLC_FIRMWARE_VERSION_REPLY) return std::nullopt;
  return FirmwareVersion{f.data[1], f.data[2], f.data[3], f.data[4], f.data[5], f.data[6], f.data[7] != 0};
}
CanFrame encode_control_mode_reply(AxisAddress from, std::uint8_t to, ControlMode mode) {
  CanFrame f = reply(from, to, Cmd::GET_CONTROL_MODE, DLC_GET_CONTROL_MODE_REPLY);
  f.data[1] = static_cast<std::uint8_t>(mode);
  return f;
}

// ---- broadcasts ----------------------------------------------------------------------------------
CanFrame encode_position(const PositionBroadcast& p) {
  CanFrame f;
  f.id = periodic_id(p.address, PeriodicType::POSITION);
  f.dlc = DLC_POSITION;
  put_u32(f, 0, static_cast<std::uint32_t>(p.ticks[0]));
  put_u32(f, 4, static_cast<std::uint32_t>(p.ticks[1]));
  return f;
}
std::optional<PositionBroadcast> decode_position(const CanFrame& f) {
  if (!is_kind(f, FrameKind::position)) return std::nullopt;
  return PositionBroadcast{id_source(f.id), {position_ticks(f, 0), position_ticks(f, 1)}};
}
CanFrame encode_status(const StatusBroadcast& s) {
  CanFrame f;
  f.id = periodic_id(s.address, PeriodicType::STATUS);
  f.dlc = DLC_STATUS;
  f.data = {s.axes[0].fault_flags, s.axes[0].mode, s.axes[1].fault_flags, s.axes[1].mode,
            s.can_status,          s.board_status,  s.tx_errors,           s.rx_errors};
  return f;
}
std::optional<StatusBroadcast> decode_status(const CanFrame& f) {
  if (!is_kind(f, FrameKind::status)) return std::nullopt;
  const auto& d = f.data;
  return StatusBroadcast{id_source(f.id), {status_axis(f, 0), status_axis(f, 1)}, d[4], d[5], d[6], d[7]};
}

}  // namespace gazestab::icub_can
