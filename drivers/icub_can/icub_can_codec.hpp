// iCub motor-control CAN codec: pure encode/decode between hal::CanFrame and plain structs,
// plus the unit conversions of CanBusMotionControl (deg <-> ticks, deg/s <-> 2^-shift ticks/ms).
// No I/O, no heap, no exceptions: every function here is real-time safe.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include "can/can_frame.hpp"
#include "icub_can/icub_can_protocol.hpp"
#include "icub_can/joint_can.hpp"

namespace gazestab::icub_can {

using hal::CanFrame;

/// One axis on the bus: board CAN address (1..14) and axis bit (0/1) within it.
struct AxisAddress {
  std::uint8_t address = 0;
  std::uint8_t axis = 0;
  friend constexpr bool operator==(AxisAddress, AxisAddress) = default;
};
constexpr AxisAddress axis_address(const JointCan& c) { return {c.address, c.axis}; }

namespace detail {
/// std::round (halves away from zero) of an x within +-2^62, without the libm call it is on
/// x86-64 (the truncating conversion is exact there, and so is the fraction x - trunc(x)).
inline double round_half_away(double x) noexcept {
  const double t = static_cast<double>(static_cast<std::int64_t>(x));
  const double fraction = x - t;
  return fraction >= 0.5 ? t + 1.0 : fraction <= -0.5 ? t - 1.0 : t;
}

/// round(x) saturated to the symmetric range +-max of Int (S_16 in CanBusMotionControl: +-32767).
template <typename Int>
Int saturate_round(double x) noexcept {
  constexpr double hi = static_cast<double>(std::numeric_limits<Int>::max());
  // Inside the range (the common case) round(x) is too: no clamp; at or beyond it, or infinite,
  // round(x) is at least hi in magnitude and saturates.
  if (std::fabs(x) < hi) return static_cast<Int>(round_half_away(x));
  if (std::isnan(x)) return 0;
  return static_cast<Int>(x > 0.0 ? hi : -hi);
}
}  // namespace detail

// ---- Units (§3, ControlBoardHelper + CanBusMotionControl::velocityMoveRaw) ------------------------
/// ticks = round((deg + zero) * encoder), saturated to int32.
std::int32_t deg_to_ticks(double deg, const JointCan& c);
/// deg = ticks / encoder - zero.
inline double ticks_to_deg(double ticks, const JointCan& c) { return ticks / c.encoder - c.zero_deg; }
/// v_can = round(v * encoder * 2^shift / 1000), saturated to +-32767 (int16, 2^-shift ticks/ms).
std::int16_t velocity_to_can(double deg_per_s, const JointCan& c);
/// encoder * 2^shift, the joint's factor in velocity_to_can: a caller converting every cycle
/// keeps it, and velocity_to_can(v, velocity_factor(c)) == velocity_to_can(v, c) (a power of two
/// scales exactly).
double velocity_factor(const JointCan& c);
inline std::int16_t velocity_to_can(double deg_per_s, double factor) noexcept {
  return detail::saturate_round<std::int16_t>(deg_per_s * factor / 1000.0);
}
double velocity_from_can(double v_can, const JointCan& c);  ///< deg/s, inverse of the above
/// velocity_from_can(v, velocity_factor(c)) == velocity_from_can(v, c): a caller decoding every
/// frame keeps the factor.
inline double velocity_from_can(double v_can, double factor) noexcept { return v_can * 1000.0 / factor; }
/// a_can = max(1, round(a * |encoder| * 2^shift / 1e6)), saturated to 32767. a <= 0 means
/// "no acceleration set", which CanBusMotionControl sends as 1.
std::int16_t accel_to_can(double deg_per_s2, const JointCan& c);
/// |encoder| * 2^shift, the joint's factor in accel_to_can and accel_from_can (exact, as
/// velocity_factor).
double accel_factor(const JointCan& c);
/// deg/s^2 of a VELOCITY_MOVE's acceleration, the inverse of the above (the boards ramp their
/// velocity reference by a_can each ms); 0 for a_can <= 0.
double accel_from_can(double a_can, const JointCan& c);
/// accel_from_can(a, accel_factor(c)) == accel_from_can(a, c).
inline double accel_from_can(double a_can, double factor) noexcept {
  return a_can > 0.0 ? a_can * 1e6 / factor : 0.0;
}
inline constexpr double kNoAccel = 0.0;

// ---- Host -> board polling commands (class 0, source = host) -------------------------------------
CanFrame encode_set_control_mode(AxisAddress a, ControlMode mode);
CanFrame encode_velocity_move(AxisAddress a, std::int16_t speed, std::int16_t accel);
/// The speed of a VELOCITY_MOVE frame (d1..2, int16 little-endian): a caller sending one axis
/// every cycle encodes its frame once and sets only the speed.
inline void set_velocity_move_speed(CanFrame& f, std::int16_t speed) noexcept {
  const auto v = static_cast<std::uint16_t>(speed);
  f.data[1] = static_cast<std::uint8_t>(v & 0xFFU);
  f.data[2] = static_cast<std::uint8_t>(v >> 8);
}
CanFrame encode_set_vel_shift(AxisAddress a, std::uint16_t shift);
CanFrame encode_set_vel_timeout(AxisAddress a, std::int16_t timeout_ms);
CanFrame encode_set_bcast_policy(AxisAddress a, std::uint32_t mask);
CanFrame encode_set_min_position(AxisAddress a, std::int32_t ticks);
CanFrame encode_stop_trajectory(AxisAddress a);
CanFrame encode_get_control_mode(AxisAddress a);
/// Protocol handshake request: d1 = host protocol major, d2 = minor (1.6).
CanFrame encode_get_firmware_version(AxisAddress a, std::uint8_t major = CAN_PROTOCOL_MAJOR,
                                     std::uint8_t minor = CAN_PROTOCOL_MINOR);
/// VELOCITY_MOVE in joint units: e.g. velocity_move(eyes_version, 10) -> 003#1CB0050100.
CanFrame velocity_move(const JointCan& c, double deg_per_s, double accel_deg_per_s2 = kNoAccel);

// ---- What a frame is, by its ID and DLC -----------------------------------------------------------
/// The decoder a frame calls for: a POSITION or STATUS broadcast, a polling message, or none.
enum class FrameKind : std::uint8_t { other, position, status, polling };
/// The kind of the frames with this ID (a table of it, built once, replaces trying the
/// decoders in turn); the DLC is checked by dlc_fits().
constexpr FrameKind frame_kind(std::uint32_t id) noexcept {
  if (id > ID_MAX) return FrameKind::other;
  if (id_class(id) == MsgClass::POLLING_MOTORCONTROL) return FrameKind::polling;
  if (id_class(id) != MsgClass::PERIODIC_MOTORCONTROL) return FrameKind::other;
  const auto type = static_cast<PeriodicType>(id_dest_or_type(id));
  return type == PeriodicType::POSITION ? FrameKind::position
         : type == PeriodicType::STATUS ? FrameKind::status
                                        : FrameKind::other;
}
/// The DLC a frame of `kind` has to have for its decoder (decode_position, decode_status,
/// decode_polling) to accept it.
constexpr bool dlc_fits(FrameKind kind, std::uint8_t dlc) noexcept {
  switch (kind) {
    case FrameKind::position: return dlc == DLC_POSITION;
    case FrameKind::status: return dlc == DLC_STATUS;
    case FrameKind::polling: return dlc >= 1 && dlc <= 8;
    case FrameKind::other: return false;
  }
  return false;
}
/// The frame is of `kind` and has the DLC its decoder accepts.
constexpr bool is_kind(const CanFrame& f, FrameKind kind) noexcept {
  return frame_kind(f.id) == kind && dlc_fits(kind, f.dlc);
}

// ---- Generic polling decoder (the board mock; reading another host's torso commands) -------------
/// Who a polling frame is from and to, and what it asks.
struct PollingHeader {
  std::uint8_t source = 0;
  std::uint8_t dest = 0;
  std::uint8_t axis = 0;
  std::uint8_t cmd = 0;    ///< raw command id (7 bits); compare with Cmd via is()
  std::uint8_t nargs = 0;  ///< dlc - 1

  constexpr bool is(Cmd c) const { return cmd == static_cast<std::uint8_t>(c); }
  AxisAddress target() const { return {dest, axis}; }
};
struct PollingMessage : PollingHeader {
  std::array<std::uint8_t, 7> args{};  ///< data[1..7]

  /// Little-endian argument fields at byte offset `at` of args (0 = data[1]); 0 if out of range.
  constexpr std::uint8_t u8(std::size_t at) const { return at < nargs ? args[at] : 0; }
  constexpr std::uint16_t u16(std::size_t at) const {
    return static_cast<std::uint16_t>(u8(at) | (u8(at + 1) << 8));
  }
  constexpr std::int16_t i16(std::size_t at) const { return static_cast<std::int16_t>(u16(at)); }
  constexpr std::uint32_t u32(std::size_t at) const {
    return static_cast<std::uint32_t>(u16(at)) | (static_cast<std::uint32_t>(u16(at + 2)) << 16);
  }
  constexpr std::int32_t i32(std::size_t at) const { return static_cast<std::int32_t>(u32(at)); }
};
/// The header of a class-0 frame whose DLC fits (is_kind(f, FrameKind::polling)), without the
/// copy of its arguments: a reader that knows its command takes them from the frame (arg_i16).
constexpr PollingHeader polling_header(const CanFrame& f) noexcept {
  return {id_source(f.id), id_dest_or_type(f.id),
          static_cast<std::uint8_t>((f.data[0] & DATA0_AXIS_BIT) != 0 ? 1 : 0),
          static_cast<std::uint8_t>(f.data[0] & DATA0_CMD_MASK), static_cast<std::uint8_t>(f.dlc - 1)};
}
/// The little-endian int16 at byte offset `at` of a polling frame's arguments (0 = data[1]), as
/// PollingMessage::i16 reads it where the frame has those bytes (at + 2 <= nargs: the caller checks).
constexpr std::int16_t arg_i16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::int16_t>(f.data[at + 1] | (f.data[at + 2] << 8));
}
/// Class-0 frame with dlc >= 1, else nullopt.
constexpr std::optional<PollingMessage> decode_polling(const CanFrame& f) {
  if (!is_kind(f, FrameKind::polling)) return std::nullopt;
  PollingMessage m;
  static_cast<PollingHeader&>(m) = polling_header(f);
  for (std::size_t i = 0; i < m.args.size(); ++i) m.args[i] = i < m.nargs ? f.data[i + 1] : 0;
  return m;
}
/// The ICUBCANPROTO_POL_MC_CMD__ name without prefix, "" if unknown.
std::string_view command_name(std::uint8_t cmd);
/// The icubCanProto_controlmode_t name ("idle", "velocity", ...), "" if unknown.
std::string_view control_mode_name(std::uint8_t mode);
std::optional<ControlMode> control_mode_from_name(std::string_view name);

// ---- Board -> host replies -------------------------------------------------------------------------
/// GET_FIRMWARE_VERSION reply, DLC 8: board type, fw major, fw version, build, proto major/minor, ack.
struct FirmwareVersion {
  std::uint8_t board_type = 0;
  std::uint8_t fw_major = 0;    ///< version >> 8
  std::uint8_t fw_version = 0;  ///< version & 0xff
  std::uint8_t build = 0;
  std::uint8_t proto_major = 0;
  std::uint8_t proto_minor = 0;
  bool ack = false;  ///< board accepted the host's protocol (sets _can_protocol_ack)
  friend constexpr bool operator==(const FirmwareVersion&, const FirmwareVersion&) = default;
};
/// Reply frame: ID class 0, source = board address, dest = `to`, data[0] echoed from the request.
CanFrame encode_firmware_version_reply(AxisAddress from, std::uint8_t to, const FirmwareVersion& v);
std::optional<FirmwareVersion> decode_firmware_version_reply(const CanFrame& f);
/// GET_CONTROL_MODE reply, DLC 3: d1 = mode, d2 = 0.
CanFrame encode_control_mode_reply(AxisAddress from, std::uint8_t to, ControlMode mode);

// ---- Periodic broadcasts (class 1) -----------------------------------------------------------------
struct PositionBroadcast {
  std::uint8_t address = 0;
  std::array<std::int32_t, 2> ticks{};  ///< joint ticks of axis 0 and 1
};
CanFrame encode_position(const PositionBroadcast& p);
std::optional<PositionBroadcast> decode_position(const CanFrame& f);
/// The ticks of `axis` (0 or 1) in a frame known to be a POSITION broadcast (its ID and DLC
/// checked): d0..3 axis 0, d4..7 axis 1, int32 little-endian.
inline std::int32_t position_ticks(const CanFrame& f, std::uint8_t axis) noexcept {
  const std::uint8_t* d = f.data.data() + 4U * axis;  // one load where the host is little-endian
  return static_cast<std::int32_t>(std::uint32_t{d[0]} | std::uint32_t{d[1]} << 8U |
                                   std::uint32_t{d[2]} << 16U | std::uint32_t{d[3]} << 24U);
}

struct AxisStatus {
  std::uint8_t fault_flags = 0;  ///< 0x01 undervoltage, 0x02 overvoltage, 0x04 external, 0x08 overcurrent ...
  std::uint8_t mode = 0;         ///< raw icubCanProto_controlmode_t byte
  friend constexpr bool operator==(AxisStatus, AxisStatus) = default;
};
struct StatusBroadcast {
  std::uint8_t address = 0;
  std::array<AxisStatus, 2> axes{};
  std::uint8_t can_status = 0;
  std::uint8_t board_status = 0;
  std::uint8_t tx_errors = 0;  ///< only filled on the 5-second message
  std::uint8_t rx_errors = 0;
};
CanFrame encode_status(const StatusBroadcast& s);
std::optional<StatusBroadcast> decode_status(const CanFrame& f);
/// The status of `axis` (0 or 1) in a frame known to be a STATUS broadcast.
inline AxisStatus status_axis(const CanFrame& f, std::uint8_t axis) noexcept {
  return {f.data[2U * axis], f.data[2U * axis + 1U]};
}

}  // namespace gazestab::icub_can
