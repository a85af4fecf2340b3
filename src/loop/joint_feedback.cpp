#include "loop/joint_feedback.hpp"

namespace gazestab::loop {
namespace {

using icub_can::AxisAddress;

void apply_position(const JointMap& map, EncoderPlausibility& encoders,
                    const icub_can::PositionBroadcast& p, std::int64_t rx_ns, JointFeedback& fb) {
  using Verdict = EncoderPlausibility::Verdict;
  for (std::uint8_t axis = 0; axis < 2; ++axis) {
    const auto joint = map.joint_at(AxisAddress{p.address, axis});
    if (!joint) continue;
    const auto i = static_cast<std::size_t>(index(*joint));
    const double q_deg = icub_can::ticks_to_deg(p.ticks[axis], map.can(*joint));
    fb.position_rx_ns[i] = rx_ns;
    const auto verdict = encoders.judge(*joint, q_deg, rx_ns, fb.q_deg[i], fb.q_stamp_ns[i]);
    if (verdict != Verdict::accept && verdict != Verdict::reanchored) continue;
    fb.q_deg[i] = q_deg;
    fb.q_stamp_ns[i] = rx_ns;
  }
  ++fb.counters.positions;
}

void apply_status(const JointMap& map, const icub_can::StatusBroadcast& s, std::int64_t rx_ns,
                  JointFeedback& fb) {
  for (std::uint8_t axis = 0; axis < 2; ++axis) {
    const auto joint = map.joint_at(AxisAddress{s.address, axis});
    if (!joint) continue;
    const auto i = static_cast<std::size_t>(index(*joint));
    fb.mode[i] = s.axes[axis].mode;
    fb.fault[i] = s.axes[axis].fault_flags;
    fb.mode_stamp_ns[i] = rx_ns;
    fb.status_seen[i] = true;
  }
  ++fb.counters.statuses;
}

/// A command to one of our joints from another host: a torso velocity (the torso host's, an
/// input of the estimator), or a VELOCITY_MOVE / SET_CONTROL_MODE to a head joint (someone else
/// commands the head: recorded per group).
bool apply_command(const JointMap& map, const icub_can::PollingMessage& m, std::int64_t rx_ns,
                   JointFeedback& fb) {
  const bool velocity = m.is(icub_can::Cmd::VELOCITY_MOVE);
  if (!velocity && !m.is(icub_can::Cmd::SET_CONTROL_MODE)) return false;
  const auto joint = map.joint_at(m.target());
  if (!joint) return false;
  const int j = index(*joint);
  if (j >= kNumTorsoJoints) {
    auto& foreign = fb.foreign[static_cast<std::size_t>(head_group(j - kNumTorsoJoints))];
    foreign = {rx_ns, static_cast<std::uint8_t>(j), m.cmd};
    ++fb.counters.foreign_commands;
    return true;
  }
  if (!velocity || m.nargs < 4) return false;
  const auto i = static_cast<std::size_t>(j);
  fb.torso_cmd_deg_s[i] = icub_can::velocity_from_can(m.i16(0), map.can(*joint));
  fb.torso_cmd_accel_deg_s2[i] = icub_can::accel_from_can(m.i16(2), map.can(*joint));
  fb.torso_cmd_stamp_ns[i] = rx_ns;
  ++fb.counters.torso_commands;
  return true;
}

/// A board's answer to our GET_FIRMWARE_VERSION (DLC 8, source = the board, dest = us, 0): it is
/// up and handshaken. A reply to another host's request says nothing about our handshake.
bool apply_firmware_reply(const JointMap& map, const icub_can::PollingMessage& m,
                          std::int64_t rx_ns, JointFeedback& fb) {
  if (!m.is(icub_can::Cmd::GET_FIRMWARE_VERSION) || m.source == 0 || m.dest != 0 || m.nargs < 7) {
    return false;
  }
  const auto joint = map.joint_at(icub_can::AxisAddress{m.source, m.axis});
  if (!joint) return false;
  fb.firmware_stamp_ns[static_cast<std::size_t>(index(*joint))] = rx_ns;
  ++fb.counters.firmware_replies;
  return true;
}

/// A board's answer to GET_CONTROL_MODE (class 0, source = the board): the axis' mode, for a
/// STATUS broadcast that was lost (boards send STATUS only on change and every 5 s).
bool apply_mode_reply(const JointMap& map, const icub_can::PollingMessage& m,
                      std::int64_t rx_ns, JointFeedback& fb) {
  if (!m.is(icub_can::Cmd::GET_CONTROL_MODE) || m.source == 0 || m.nargs < 1) return false;
  const auto joint = map.joint_at(icub_can::AxisAddress{m.source, m.axis});
  if (!joint) return false;
  const auto i = static_cast<std::size_t>(index(*joint));
  fb.mode[i] = m.u8(0);
  fb.mode_stamp_ns[i] = rx_ns;
  fb.status_seen[i] = true;
  ++fb.counters.statuses;
  return true;
}

}  // namespace

const char* to_string(HeadGroup group) noexcept {
  return group == HeadGroup::neck ? "neck" : "eyes";
}

void apply_frame(const JointMap& map, EncoderPlausibility& encoders, const hal::CanFrame& frame,
                 std::int64_t rx_ns, JointFeedback& fb) noexcept {
  if (const auto p = icub_can::decode_position(frame)) {
    apply_position(map, encoders, *p, rx_ns, fb);
  } else if (const auto s = icub_can::decode_status(frame)) {
    apply_status(map, *s, rx_ns, fb);
  } else if (const auto m = icub_can::decode_polling(frame);
             !(m && (apply_command(map, *m, rx_ns, fb) || apply_mode_reply(map, *m, rx_ns, fb) ||
                     apply_firmware_reply(map, *m, rx_ns, fb)))) {
    ++fb.counters.other;
  }
}

bool positions_fresh(const JointFeedback& fb, std::int64_t now_ns, std::int64_t timeout_ns) noexcept {
  for (const auto stamp : fb.q_stamp_ns) {
    if (now_ns - stamp > timeout_ns) return false;
  }
  return true;
}

}  // namespace gazestab::loop
