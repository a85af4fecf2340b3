#include "loop/joint_feedback.hpp"

namespace gazestab::loop {
namespace {

using icub_can::FrameKind;
using icub_can::PollingHeader;

std::size_t at(std::int8_t joint) { return static_cast<std::size_t>(joint); }

void apply_status(const std::array<std::int8_t, 2>& joints, const hal::CanFrame& f, JointFeedback& fb) {
  for (std::uint8_t axis = 0; axis < 2; ++axis) {
    const std::int8_t j = joints[axis];
    if (j < 0) continue;
    const icub_can::AxisStatus s = icub_can::status_axis(f, axis);
    fb.mode[at(j)] = s.mode;
    fb.fault[at(j)] = s.fault_flags;
    fb.mode_stamp_ns[at(j)] = f.rx_time_ns;
    fb.status_seen[at(j)] = true;
  }
  ++fb.counters.statuses;
}

/// A board's answer to our GET_FIRMWARE_VERSION (DLC 8, source = the board, dest = us, 0): it is
/// up and handshaken. A reply to another host's request says nothing about our handshake.
bool apply_firmware_reply(std::int8_t joint, const PollingHeader& m, std::int64_t rx_ns,
                          JointFeedback& fb) {
  if (!m.is(icub_can::Cmd::GET_FIRMWARE_VERSION) || m.source == 0 || m.dest != 0 || m.nargs < 7 ||
      joint < 0) {
    return false;
  }
  fb.firmware_stamp_ns[at(joint)] = rx_ns;
  ++fb.counters.firmware_replies;
  return true;
}

/// A board's answer to GET_CONTROL_MODE (class 0, source = the board): the axis' mode, for a
/// STATUS broadcast that was lost (boards send STATUS only on change and every 5 s).
bool apply_mode_reply(std::int8_t joint, const PollingHeader& m, const hal::CanFrame& f,
                      std::int64_t rx_ns, JointFeedback& fb) {
  if (!m.is(icub_can::Cmd::GET_CONTROL_MODE) || m.source == 0 || m.nargs < 1 || joint < 0) return false;
  fb.mode[at(joint)] = f.data[1];
  fb.mode_stamp_ns[at(joint)] = rx_ns;
  fb.status_seen[at(joint)] = true;
  ++fb.counters.statuses;
  return true;
}

std::int8_t joint_at(const JointMap& map, std::uint8_t address, std::uint8_t axis) {
  const auto joint = map.joint_at({address, axis});
  return joint ? static_cast<std::int8_t>(index(*joint)) : std::int8_t{-1};
}

}  // namespace

const char* to_string(HeadGroup group) noexcept {
  return group == HeadGroup::neck ? "neck" : "eyes";
}

FrameDecoder::FrameDecoder(const JointMap& map) noexcept {
  for (std::uint32_t id = 0; id < kRoutedIds; ++id) {
    Route& r = routes_[id];
    r.kind = icub_can::frame_kind(id);
    for (std::uint8_t axis = 0; axis < 2; ++axis) {
      r.source[axis] = joint_at(map, icub_can::id_source(id), axis);
      if (r.kind == FrameKind::polling) r.dest[axis] = joint_at(map, icub_can::id_dest_or_type(id), axis);
    }
  }
  for (int j = 0; j < kNumJoints; ++j) can_[static_cast<std::size_t>(j)] = map.can(static_cast<Joint>(j));
  for (int j = 0; j < kNumTorsoJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    torso_velocity_factor_[k] = icub_can::velocity_factor(can_[k]);
    torso_accel_factor_[k] = icub_can::accel_factor(can_[k]);
  }
}

void FrameDecoder::apply(const hal::CanFrame& frame, std::int64_t rx_ns,
                         EncoderPlausibility& encoders, JointFeedback& fb) const noexcept {
  hal::CanFrame stamped = frame;
  stamped.rx_time_ns = rx_ns;
  apply(std::span(&stamped, 1), encoders, fb);
}

void FrameDecoder::apply(std::span<const hal::CanFrame> frames, EncoderPlausibility& encoders,
                         JointFeedback& fb) const noexcept {
  for (const hal::CanFrame& frame : frames) {
    if (frame.id < kRoutedIds) {
      const Route& r = routes_[frame.id];
      if (icub_can::dlc_fits(r.kind, frame.dlc)) {
        switch (r.kind) {
          case FrameKind::position: apply_position(r, frame, encoders, fb); continue;
          case FrameKind::status: apply_status(r.source, frame, fb); continue;
          case FrameKind::polling:
            if (apply_polling(r, frame, fb)) continue;
            break;
          case FrameKind::other: break;
        }
      }
    }
    ++fb.counters.other;
  }
}

void FrameDecoder::apply_position(const Route& r, const hal::CanFrame& f, EncoderPlausibility& encoders,
                                  JointFeedback& fb) const noexcept {
  using Verdict = EncoderPlausibility::Verdict;
  const std::int64_t rx_ns = f.rx_time_ns;
  for (std::uint8_t axis = 0; axis < 2; ++axis) {
    const std::int8_t j = r.source[axis];
    if (j < 0) continue;
    const std::size_t i = at(j);
    const auto joint = static_cast<Joint>(j);
    const std::int32_t ticks = icub_can::position_ticks(f, axis);
    fb.position_rx_ns[i] = rx_ns;
    // The ticks of the accepted position again: the same degrees, judged without converting them.
    if (ticks == fb.q_ticks[i] && encoders.accept_unmoved(joint, rx_ns, fb.q_stamp_ns[i])) {
      fb.q_stamp_ns[i] = rx_ns;
      continue;
    }
    const double q_deg = icub_can::ticks_to_deg(ticks, can_[i]);
    const auto verdict = encoders.judge(joint, q_deg, rx_ns, fb.q_deg[i], fb.q_stamp_ns[i]);
    if (verdict != Verdict::accept && verdict != Verdict::reanchored) continue;
    fb.q_deg[i] = q_deg;
    fb.q_ticks[i] = ticks;
    fb.q_stamp_ns[i] = rx_ns;
  }
  ++fb.counters.positions;
}

bool FrameDecoder::apply_polling(const Route& r, const hal::CanFrame& f, JointFeedback& fb) const noexcept {
  const PollingHeader m = icub_can::polling_header(f);  // apply() checked the DLC
  const std::int8_t from = r.source[m.axis];
  const std::int64_t rx_ns = f.rx_time_ns;
  return apply_command(r, m, f, rx_ns, fb) || apply_mode_reply(from, m, f, rx_ns, fb) ||
         apply_firmware_reply(from, m, rx_ns, fb);
}

/// A command to one of our joints from another host: a torso velocity (the torso host's, an
/// input of the estimator), or a VELOCITY_MOVE / SET_CONTROL_MODE to a head joint (someone else
/// commands the head: recorded per group).
bool FrameDecoder::apply_command(const Route& r, const PollingHeader& m, const hal::CanFrame& f,
                                 std::int64_t rx_ns, JointFeedback& fb) const noexcept {
  const bool velocity = m.is(icub_can::Cmd::VELOCITY_MOVE);
  if (!velocity && !m.is(icub_can::Cmd::SET_CONTROL_MODE)) return false;
  const int j = r.dest[m.axis];
  if (j < 0) return false;
  if (j >= kNumTorsoJoints) {
    auto& foreign = fb.foreign[static_cast<std::size_t>(head_group(j - kNumTorsoJoints))];
    foreign = {rx_ns, static_cast<std::uint8_t>(j), m.cmd};
    ++fb.counters.foreign_commands;
    return true;
  }
  if (!velocity || m.nargs < 4) return false;
  const auto i = static_cast<std::size_t>(j);
  fb.torso_cmd_deg_s[i] = icub_can::velocity_from_can(icub_can::arg_i16(f, 0), torso_velocity_factor_[i]);
  fb.torso_cmd_accel_deg_s2[i] = icub_can::accel_from_can(icub_can::arg_i16(f, 2), torso_accel_factor_[i]);
  fb.torso_cmd_stamp_ns[i] = rx_ns;
  ++fb.counters.torso_commands;
  return true;
}

bool positions_fresh(const JointFeedback& fb, std::int64_t now_ns, std::int64_t timeout_ns) noexcept {
  for (const auto stamp : fb.q_stamp_ns) {
    if (now_ns - stamp > timeout_ns) return false;
  }
  return true;
}

}  // namespace gazestab::loop
