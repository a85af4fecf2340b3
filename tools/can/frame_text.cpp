#include "frame_text.hpp"

#include <fmt/format.h>

#include "candump_format.hpp"

namespace gazestab::tools {
namespace {

using namespace icub_can;

std::string axis_label(const JointMap& map, AxisAddress a) {
  if (const auto j = map.joint_at(a)) return std::string(name(*j));
  return fmt::format("addr{}.axis{}", a.address, a.axis);
}

std::string command_label(std::uint8_t cmd) {
  const auto n = command_name(cmd);
  return n.empty() ? fmt::format("CMD_{}", cmd) : std::string(n);
}

std::string mode_label(std::uint8_t mode) {
  const auto n = control_mode_name(mode);
  return n.empty() ? fmt::format("0x{:02X}", mode) : std::string(n);
}

std::string raw_args(const PollingMessage& m) {
  std::string s;
  for (std::size_t i = 0; i < m.nargs; ++i) s += fmt::format("{:02X}", m.args[i]);
  return s;
}

/// Arguments of a host -> board command, in joint units where the joint is known.
std::string command_args(const PollingMessage& m, const JointMap& map) {
  const auto joint = map.joint_at(m.target());
  if (m.is(Cmd::VELOCITY_MOVE) && m.nargs == 4) {
    if (!joint) return fmt::format("{} acc {}", m.i16(0), m.i16(2));
    return fmt::format("{:.3f} deg/s acc {}", velocity_from_can(m.i16(0), map.can(*joint)), m.i16(2));
  }
  if (m.is(Cmd::SET_CONTROL_MODE) && m.nargs == 1) return mode_label(m.u8(0));
  if ((m.is(Cmd::SET_VEL_SHIFT) || m.is(Cmd::SET_VEL_TIMEOUT)) && m.nargs == 2) {
    return fmt::format("{}{}", m.i16(0), m.is(Cmd::SET_VEL_TIMEOUT) ? " ms" : "");
  }
  if (m.is(Cmd::SET_BCAST_POLICY) && m.nargs == 4) return fmt::format("0x{:08X}", m.u32(0));
  if (m.is(Cmd::GET_FIRMWARE_VERSION) && m.nargs == 2) return fmt::format("proto {}.{}", m.u8(0), m.u8(1));
  if ((m.is(Cmd::SET_MIN_POSITION) || m.is(Cmd::SET_MAX_POSITION)) && m.nargs == 4 && joint) {
    return fmt::format("{:.3f} deg", ticks_to_deg(m.i32(0), map.can(*joint)));
  }
  return raw_args(m);
}

std::string describe_polling(const hal::CanFrame& f, const PollingMessage& m, const JointMap& map) {
  if (m.source == HOST_ADDRESS || m.dest != HOST_ADDRESS) {
    std::string args = command_args(m, map);
    return fmt::format("{} {}{}{}", command_label(m.cmd), axis_label(map, m.target()), args.empty() ? "" : " ", args);
  }
  // Reply: the board is the source.
  const AxisAddress from{m.source, m.axis};
  if (const auto v = decode_firmware_version_reply(f)) {
    return fmt::format("REPLY GET_FIRMWARE_VERSION {} type {} fw {}.{} build {} proto {}.{} ack {}",
                       axis_label(map, from), v->board_type, v->fw_major, v->fw_version, v->build,
                       v->proto_major, v->proto_minor, v->ack ? 1 : 0);
  }
  return fmt::format("REPLY {} {} {}", command_label(m.cmd), axis_label(map, from), raw_args(m));
}

std::string describe_position(const PositionBroadcast& p, const JointMap& map) {
  std::string s = "POSITION";
  for (std::uint8_t axis = 0; axis < 2; ++axis) {
    const AxisAddress a{p.address, axis};
    if (const auto j = map.joint_at(a)) {
      s += fmt::format(" {}={:.3f}", name(*j), ticks_to_deg(p.ticks[axis], map.can(*j)));
    }
  }
  return s;
}

std::string describe_status(const StatusBroadcast& st, const JointMap& map) {
  std::string s = "STATUS";
  for (std::uint8_t axis = 0; axis < 2; ++axis) {
    const AxisAddress a{st.address, axis};
    if (!map.joint_at(a)) continue;
    s += fmt::format(" {}={}", axis_label(map, a), mode_label(st.axes[axis].mode));
    if (st.axes[axis].fault_flags != 0) s += fmt::format("(fault 0x{:02X})", st.axes[axis].fault_flags);
  }
  return s;
}

std::string text_of(const TextFrame& f) {
  std::array<char, kFrameTextMax> buf{};
  return std::string(buf.data(), print_frame_text(f, buf));
}

/// Names of the bits set in `bits`, can-utils' order and spelling, comma-separated.
template <std::size_t N>
std::string bit_names(std::uint32_t bits, const std::array<std::string_view, N>& names) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if ((bits & (1U << i)) != 0U) s.append(s.empty() ? "" : ",").append(names[i]);
  }
  return s;
}

/// candump -e's reading of an error frame: its classes, the controller's problems in braces
/// after controller-problem, the error counters when given.
std::string error_classes(const TextFrame& f) {
  static constexpr std::array<std::string_view, 9> kClasses = {
      "tx-timeout", "lost-arbitration", "controller-problem", "protocol-violation", "transceiver-status",
      "no-acknowledgement-on-tx", "bus-off", "bus-error", "restarted-after-bus-off"};
  static constexpr std::array<std::string_view, 7> kControllerProblems = {
      "rx-overflow", "tx-overflow", "rx-error-warning", "tx-error-warning", "rx-error-passive",
      "tx-error-passive", "back-to-error-active"};
  constexpr std::uint32_t kCrtl = hal::can_err::kCrtl;
  std::string s = bit_names(f.id() & (kCrtl - 1U), kClasses);  // the classes before controller-problem
  if ((f.id() & kCrtl) != 0U) {
    s += fmt::format("{}controller-problem{{{}}}", s.empty() ? "" : ",", bit_names(f.data[1], kControllerProblems));
  }
  if (const std::string rest = bit_names(f.id() & ~((kCrtl << 1U) - 1U), kClasses); !rest.empty()) {
    s += (s.empty() ? "" : ",") + rest;
  }
  if (f.data[6] != 0 || f.data[7] != 0) {
    s += fmt::format("{}error-counter-tx-rx{{{{{}}}{{{}}}}}", s.empty() ? "" : ",", f.data[6], f.data[7]);
  }
  return s.empty() ? "no error class" : s;
}

}  // namespace

std::string describe_frame(const TextFrame& f, const JointMap& map) {
  if (f.error()) return fmt::format("ERRORFRAME {} {}", text_of(f), error_classes(f));
  if (f.remote()) return "REMOTE_REQUEST " + text_of(f);
  if (f.extended()) return "EXTENDED " + text_of(f);
  return describe_frame(to_can_frame(f), map);
}

std::string describe_frame(const hal::CanFrame& f, const JointMap& map) {
  if (const auto m = decode_polling(f)) return describe_polling(f, *m, map);
  if (const auto p = decode_position(f)) return describe_position(*p, map);
  if (const auto s = decode_status(f)) return describe_status(*s, map);
  if (id_class(f.id) == MsgClass::PERIODIC_MOTORCONTROL) {
    return fmt::format("PERIODIC type {} from {} {}", id_dest_or_type(f.id), id_source(f.id), frame_to_string(f));
  }
  return fmt::format("OTHER {}", frame_to_string(f));
}

}  // namespace gazestab::tools
