#include "sim/sim_transport.hpp"

#include <numbers>

namespace gazestab::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

SimTransport::SimTransport(const RobotDescription& nominal, const SimParams& params,
                           std::uint64_t seed, const TorsoScript& script)
    : head_(nominal, params, seed),
      map_(nominal),
      script_(script),
      torso_(motion::kExperimentAWaypoints, kTorsoSpeedDegS, kTorsoPauseS, script.loop),
      push_(script.push_seed, script.push_amplitude_deg),
      start_ns_(params.start_time_ns),
      next_torso_ns_(params.start_time_ns),
      now_ns_(params.start_time_ns),
      torso_q_deg_{params.initial_q_deg[0], params.initial_q_deg[1], params.initial_q_deg[2]} {}

hal::IoResult SimTransport::can_send(const hal::CanFrame& frame) noexcept {
  head_.can_send(frame);
  return hal::IoResult::ok;
}

loop::CanBatch SimTransport::can_receive_batch(std::span<hal::CanFrame> out) noexcept {
  loop::CanBatch batch;
  for (; batch.count < out.size() && host_count_ > 0; ++batch.count, --host_count_) {
    out[batch.count] = host_frames_[host_head_];
    host_head_ = (host_head_ + 1) % host_frames_.size();
  }
  while (batch.count < out.size() && head_.can_receive(out[batch.count])) ++batch.count;
  batch.end = batch.count == out.size() ? hal::IoResult::ok : hal::IoResult::nothing;
  return batch;
}

std::ptrdiff_t SimTransport::imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept {
  rx_time_ns = now_ns_;
  return static_cast<std::ptrdiff_t>(head_.imu_read(out));
}

bool SimTransport::imu_write(std::span<const std::uint8_t> bytes) noexcept {
  return head_.imu_write(bytes);
}

void SimTransport::advance_to(std::int64_t t_ns) noexcept {
  while (next_torso_ns_ <= t_ns) {
    head_.step_to(next_torso_ns_);
    torso_host_cycle(next_torso_ns_);
    next_torso_ns_ += kTorsoPeriodNs;
  }
  head_.step_to(t_ns);
  if (t_ns > now_ns_) now_ns_ = t_ns;
}

void SimTransport::send_from_other_host(hal::CanFrame frame, std::int64_t t_ns) noexcept {
  frame.rx_time_ns = t_ns;
  head_.can_send(frame);
  if (host_count_ == host_frames_.size()) {
    ++status_.rx_dropped;
    return;
  }
  host_frames_[(host_head_ + host_count_) % host_frames_.size()] = frame;
  ++host_count_;
}

void SimTransport::torso_host_cycle(std::int64_t t_ns) noexcept {
  const double t = static_cast<double>(t_ns - start_ns_) * 1e-9 - script_.start_delay_s;
  if (t < 0.0) return;
  if (script_.push_amplitude_deg > 0.0) {
    const auto v = push_.velocity(t);
    head_.set_external_torso_velocity(Eigen::Vector3d(v[0], v[1], v[2]) * kDeg);
  }
  if (!script_.self_motion) return;
  if (!torso_enabled_) {
    for (int i = 0; i < kNumTorsoJoints; ++i) {
      send_from_other_host(icub_can::encode_set_control_mode(map_.address_of(static_cast<Joint>(i)),
                                                  icub_can::ControlMode::velocity),
                t_ns);
    }
    torso_enabled_ = true;
  }
  // The host integrates its own commands (open loop), so an external push in experiment C
  // is not fought back: the two motions add up, as the experiment intends.
  const auto v = torso_.command(t, torso_q_deg_);
  for (std::size_t i = 0; i < v.size(); ++i) {
    torso_q_deg_[i] += v[i] * static_cast<double>(kTorsoPeriodNs) * 1e-9;
    send_from_other_host(icub_can::velocity_move(map_.can(static_cast<Joint>(i)), v[i], kTorsoAccelDegS2), t_ns);
  }
}

}  // namespace gazestab::sim
