#include "sim/board_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string_view>

namespace gazestab::boards {
namespace {

using icub_can::Cmd;
using icub_can::ControlMode;

constexpr std::int32_t DEFAULT_MAX_POSITION = 5000;  ///< firmware default limits, +-ticks (§2.3)

bool velocity_like(ControlMode m) {
  return m == ControlMode::velocity || m == ControlMode::mixed || m == ControlMode::impedance_vel;
}

/// Modes the emulated boards can be switched to (others are refused).
bool supported_mode(ControlMode m) {
  switch (m) {
    case ControlMode::idle: case ControlMode::forceIdle: case ControlMode::position:
    case ControlMode::velocity: case ControlMode::direct: case ControlMode::mixed:
    case ControlMode::impedance_pos: case ControlMode::impedance_vel:
      return true;
    default:
      return false;
  }
}

/// Board type and firmware version the real boards report (firmwareUpdate.txt, §4).
icub_can::FirmwareVersion firmware_of(const BoardSpec& spec) {
  const std::string_view fw(spec.firmware.data());
  icub_can::FirmwareVersion v{icub_can::BOARDTYPE_BLL, 0x01, 0x54, 0,
                              icub_can::CAN_PROTOCOL_MAJOR, icub_can::CAN_PROTOCOL_MINOR, false};
  if (fw == "MC4") {
    v.board_type = icub_can::BOARDTYPE_4DC;
    v.fw_major = 0x02;
    v.fw_version = 0x15;
  } else if (fw == "2BLLDC") {
    v.fw_version = 0x62;
  }
  return v;
}

/// Places the axis at a real-valued tick position, keeping the sub-tick part in frac.
void set_ticks(std::int32_t& position, std::int32_t& frac, std::uint16_t shift, double ticks) {
  const double whole = std::floor(ticks);
  position = static_cast<std::int32_t>(whole);
  frac = static_cast<std::int32_t>(std::floor((ticks - whole) * std::ldexp(1.0, shift)));
}

std::int32_t clamp_ticks(std::int32_t v, std::int32_t lo, std::int32_t hi) { return std::clamp(v, lo, hi); }

}  // namespace

BoardEmulator::BoardEmulator(const RobotDescription& robot, const EmulatorOptions& options)
    : map_(robot), options_(options) {
  board_index_.fill(kNoBoard);
  for (int i = 0; i < robot.num_boards && i < kMaxBoards; ++i) {
    const BoardSpec& spec = robot.boards[static_cast<std::size_t>(i)];
    if (spec.address >= icub_can::NUM_ADDRESSES) continue;
    Board& b = boards_[num_boards_];
    b.address = spec.address;
    b.period_ms = std::max<std::uint16_t>(1, spec.position_period_ms);
    b.version = firmware_of(spec);
    for (Axis& a : b.axes) {
      a.min_ticks = -DEFAULT_MAX_POSITION;
      a.max_ticks = DEFAULT_MAX_POSITION;
    }
    board_index_[spec.address] = static_cast<std::int8_t>(num_boards_);
    ++num_boards_;
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const Joint joint = static_cast<Joint>(j);
    const JointSpec& spec = robot.joint(joint);
    Board* b = board_at(spec.can.address);
    if (b == nullptr || spec.can.axis > 1) continue;
    Axis& a = b->axes[spec.can.axis];
    a.config_vel_shift = std::min<std::uint16_t>(spec.can.vel_shift, icub_can::VEL_SHIFT_MAX);
    const std::int32_t t0 = icub_can::deg_to_ticks(spec.min_deg, spec.can);
    const std::int32_t t1 = icub_can::deg_to_ticks(spec.max_deg, spec.can);
    a.min_ticks = std::min(t0, t1);
    a.max_ticks = std::max(t0, t1);
  }
  for (std::size_t i = 0; i < num_boards_; ++i) power_on(boards_[i], options.firmware_defaults);
  for (int j = 0; j < kNumJoints; ++j) {
    set_position_deg(static_cast<Joint>(j), options.home_deg[static_cast<std::size_t>(j)]);
  }
}

void BoardEmulator::power_on(Board& b, bool firmware_defaults) const {
  b.slot = 0;
  b.status_age_ms = 0;
  b.status_sent = false;
  b.last_status = {};
  b.bcast_mask = options_.bcast_mask;
  b.protocol_ack = false;
  for (Axis& a : b.axes) {
    a.mode = ControlMode::idle;
    a.desired_vel = a.set_vel = a.set_acc = 0;
    a.vel_counter = 0;
    a.frac = 0;
    a.vel_shift = firmware_defaults ? icub_can::FIRMWARE_VEL_SHIFT : a.config_vel_shift;
    a.vel_timeout_ms = firmware_defaults ? icub_can::FIRMWARE_VEL_TIMEOUT_MS : icub_can::CONFIG_VEL_TIMEOUT_MS;
  }
}

void BoardEmulator::reset(bool firmware_defaults, std::uint32_t silence_ms) {
  for (std::size_t i = 0; i < num_boards_; ++i) {
    power_on(boards_[i], firmware_defaults);
    boards_[i].off_ms = silence_ms;
  }
  ++counters_.resets;
}

bool BoardEmulator::off() const {
  for (std::size_t i = 0; i < num_boards_; ++i) {
    if (boards_[i].off_ms > 0) return true;
  }
  return false;
}

BoardEmulator::Board* BoardEmulator::board_at(std::uint8_t address) {
  if (address >= icub_can::NUM_ADDRESSES || board_index_[address] == kNoBoard) return nullptr;
  return &boards_[static_cast<std::size_t>(board_index_[address])];
}

BoardEmulator::Axis& BoardEmulator::axis_of(Joint j) {
  const auto& self = *this;
  return const_cast<Axis&>(self.axis_of(j));
}

const BoardEmulator::Axis& BoardEmulator::axis_of(Joint j) const {
  static const Axis kAbsent{};
  const icub_can::AxisAddress at = map_.address_of(j);
  if (at.address >= icub_can::NUM_ADDRESSES || board_index_[at.address] == kNoBoard || at.axis > 1) {
    return kAbsent;
  }
  return boards_[static_cast<std::size_t>(board_index_[at.address])].axes[at.axis];
}

// ---- frames in ---------------------------------------------------------------------------------

void BoardEmulator::receive(const hal::CanFrame& frame) {
  const auto m = icub_can::decode_polling(frame);
  if (!m) return;
  Board* b = board_at(m->dest);
  if (b == nullptr || m->dest == icub_can::HOST_ADDRESS) return;
  if (b->off_ms > 0) {
    ++counters_.while_off;
    return;
  }
  ++counters_.received;
  execute(*b, *m, frame.dlc);
}

void BoardEmulator::execute(Board& b, const icub_can::PollingMessage& m, std::uint8_t dlc) {
  Axis& a = b.axes[m.axis];
  const auto need = [&](std::uint8_t want) {
    if (dlc == want) return true;
    ++counters_.bad_dlc;
    return false;
  };
  if (m.is(Cmd::SET_CONTROL_MODE)) {
    if (need(icub_can::DLC_SET_CONTROL_MODE)) set_control_mode(b, a, m.u8(0));
  } else if (m.is(Cmd::VELOCITY_MOVE)) {
    if (need(icub_can::DLC_VELOCITY_MOVE)) velocity_move(a, m.i16(0), m.i16(2));
  } else if (m.is(Cmd::SET_VEL_SHIFT)) {
    if (need(icub_can::DLC_SET_VEL_SHIFT)) set_vel_shift(a, m.u16(0));
  } else if (m.is(Cmd::SET_VEL_TIMEOUT)) {
    if (need(icub_can::DLC_SET_VEL_TIMEOUT)) a.vel_timeout_ms = m.i16(0);
  } else if (m.is(Cmd::SET_BCAST_POLICY)) {
    if (need(icub_can::DLC_SET_BCAST_POLICY)) b.bcast_mask = m.u32(0);
  } else if (m.is(Cmd::SET_MIN_POSITION) || m.is(Cmd::SET_MAX_POSITION)) {
    if (need(icub_can::DLC_SET_MIN_MAX_POSITION)) (m.is(Cmd::SET_MIN_POSITION) ? a.min_ticks : a.max_ticks) = m.i32(0);
  } else if (m.is(Cmd::SET_COMMAND_POSITION)) {
    if (!need(5)) return;
    if (a.mode != ControlMode::direct) {
      ++counters_.refused_mode;
      return;
    }
    a.position = clamp_ticks(m.i32(0), a.min_ticks, a.max_ticks);
    a.frac = 0;
  } else if (m.is(Cmd::STOP_TRAJECTORY)) {
    if (velocity_like(a.mode)) a.set_vel = a.set_acc = a.desired_vel = 0;
  } else if (m.is(Cmd::GET_FIRMWARE_VERSION)) {
    if (need(icub_can::DLC_GET_FIRMWARE_VERSION)) answer_firmware_version(b, m);
  } else if (m.is(Cmd::GET_CONTROL_MODE)) {
    push(icub_can::encode_control_mode_reply({b.address, m.axis}, m.source, a.mode));
  } else {
    ++counters_.unsupported;
  }
}

void BoardEmulator::set_control_mode(Board& b, Axis& a, std::uint8_t raw) {
  auto mode = static_cast<ControlMode>(raw);
  const bool from_fault = a.mode == ControlMode::hwFault;
  const bool leaves_idle = a.mode == ControlMode::idle && mode != ControlMode::idle &&
                           mode != ControlMode::forceIdle;
  if (!supported_mode(mode) || (from_fault && mode != ControlMode::forceIdle) ||
      (leaves_idle && options_.require_protocol_ack && !b.protocol_ack)) {
    ++counters_.refused_mode;
    return;
  }
  if (mode == ControlMode::forceIdle) mode = ControlMode::idle;
  if (mode == a.mode) return;
  a.mode = mode;  // switch_control_mode: _desired = _position, _desired_vel = 0
  a.desired_vel = a.set_vel = a.set_acc = 0;
}

void BoardEmulator::velocity_move(Axis& a, std::int16_t speed, std::int16_t accel) {
  if (!velocity_like(a.mode)) {
    ++counters_.refused_mode;
    return;
  }
  a.set_vel = speed;
  a.set_acc = accel;
  a.vel_counter = 0;
}

void BoardEmulator::set_vel_shift(Axis& a, std::uint16_t shift) {
  if (shift > icub_can::VEL_SHIFT_MAX) {
    ++counters_.unsupported;
    return;
  }
  a.vel_shift = shift;
  a.frac = 0;
}

void BoardEmulator::answer_firmware_version(Board& b, const icub_can::PollingMessage& m) {
  b.protocol_ack = m.u8(0) == icub_can::CAN_PROTOCOL_MAJOR && m.u8(1) <= icub_can::CAN_PROTOCOL_MINOR;
  icub_can::FirmwareVersion v = b.version;
  v.ack = b.protocol_ack;
  push(icub_can::encode_firmware_version_reply({b.address, m.axis}, m.source, v));
}

// ---- the 1 ms board loop -----------------------------------------------------------------------

void BoardEmulator::step_1ms() {
  for (std::size_t i = 0; i < num_boards_; ++i) {
    Board& b = boards_[i];
    if (b.off_ms > 0) {  // powered off: the joints hold still (idle), nothing is sent
      --b.off_ms;
      continue;
    }
    for (Axis& a : b.axes) step_axis(a);
    broadcast(b);
    b.slot = static_cast<std::uint16_t>((b.slot + 1U) % b.period_ms);
    if (b.status_age_ms < UINT32_MAX) ++b.status_age_ms;
  }
  ++time_ms_;
}

void BoardEmulator::step_axis(Axis& a) {
  if (!velocity_like(a.mode)) return;  // idle / position / direct: the joint holds still
  if (a.vel_counter <= a.vel_timeout_ms) ++a.vel_counter;
  if (a.vel_counter > a.vel_timeout_ms) a.set_vel = a.desired_vel = 0;  // watchdog: abrupt stop
  const std::int32_t dv = std::clamp(a.set_vel - a.desired_vel, -std::abs(a.set_acc), std::abs(a.set_acc));
  a.desired_vel += dv;
  a.frac += a.desired_vel;
  const std::int32_t whole = a.frac >> a.vel_shift;  // floor: the remainder stays in [0, 2^shift)
  a.frac -= whole * (std::int32_t{1} << a.vel_shift);
  a.position += whole;
  const bool above = a.position >= a.max_ticks && a.desired_vel > 0;
  const bool below = a.position <= a.min_ticks && a.desired_vel < 0;
  if (above || below) {  // check_range.c: velocity zeroed at the limit
    a.position = clamp_ticks(a.position, a.min_ticks, a.max_ticks);
    a.frac = 0;
    a.set_vel = a.desired_vel = 0;
  }
}

void BoardEmulator::broadcast(Board& b) {
  using icub_can::PeriodicType;
  if (b.slot == icub_can::SLOT_POSITION % b.period_ms && (b.bcast_mask & icub_can::bcast_bit(PeriodicType::POSITION)) != 0) {
    push(icub_can::encode_position({b.address, {b.axes[0].position, b.axes[1].position}}));
  }
  if (b.slot != icub_can::SLOT_STATUS % b.period_ms || (b.bcast_mask & icub_can::bcast_bit(PeriodicType::STATUS)) == 0) {
    return;
  }
  const std::array<icub_can::AxisStatus, 2> now{icub_can::AxisStatus{0, static_cast<std::uint8_t>(b.axes[0].mode)},
                                                icub_can::AxisStatus{0, static_cast<std::uint8_t>(b.axes[1].mode)}};
  if (b.status_sent && now == b.last_status && b.status_age_ms < icub_can::BOARDSTATUSTIME_MS) return;
  push(icub_can::encode_status({b.address, now, 0, 0, 0, 0}));
  b.status_sent = true;
  b.last_status = now;
  b.status_age_ms = 0;
}

void BoardEmulator::push(const hal::CanFrame& f) {
  if (num_outputs_ == kMaxOutputs) {
    ++counters_.outputs_dropped;
    return;
  }
  outputs_[num_outputs_++] = f;
}

// ---- true state --------------------------------------------------------------------------------

double BoardEmulator::position_deg(Joint j) const {
  const Axis& a = axis_of(j);
  const double ticks = a.position + std::ldexp(static_cast<double>(a.frac), -static_cast<int>(a.vel_shift));
  return icub_can::ticks_to_deg(ticks, map_.can(j));
}

double BoardEmulator::velocity_deg_s(Joint j) const {
  const Axis& a = axis_of(j);
  const double ticks_per_ms = std::ldexp(static_cast<double>(a.desired_vel), -static_cast<int>(a.vel_shift));
  return ticks_per_ms * 1000.0 / map_.can(j).encoder;
}

ControlMode BoardEmulator::mode(Joint j) const { return axis_of(j).mode; }

void BoardEmulator::set_position_deg(Joint j, double deg) {
  const icub_can::AxisAddress at = map_.address_of(j);
  if (board_at(at.address) == nullptr || at.axis > 1) return;
  Axis& a = axis_of(j);
  const icub_can::JointCan& c = map_.can(j);
  const double ticks = std::clamp((deg + c.zero_deg) * c.encoder, static_cast<double>(a.min_ticks),
                                  static_cast<double>(a.max_ticks));
  set_ticks(a.position, a.frac, a.vel_shift, ticks);
}

}  // namespace gazestab::boards
