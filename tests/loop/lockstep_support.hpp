// Shared by the loop tests: the sim settings, a lockstep run with a gaze-slip meter, and a
// transport decorator that breaks sensors on demand.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <functional>

#include "sim/lockstep.hpp"
#include "app/settings.hpp"

namespace gazestab::test {

inline app::Settings sim_settings() {
  return app::load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml");
}

/// kFF (no IMU phases): the sim settings with source = "kff".
inline app::Settings kff_settings() {
  auto settings = sim_settings();
  settings.controller.estimation.source = est::Source::kff;
  return settings;
}

/// Exp A's torso motion, starting early (0.3 s) so the head has work to do soon.
inline sim::TorsoScript early_torso_motion() {
  sim::TorsoScript t;
  t.self_motion = true;
  t.start_delay_s = 0.3;
  return t;
}

/// Angle turned by the true left camera between two poses, rad.
inline double camera_turn(const Eigen::Matrix4d& before, const Eigen::Matrix4d& after) {
  const Eigen::Matrix3d dR = before.topLeftCorner<3, 3>().transpose() * after.topLeftCorner<3, 3>();
  return Eigen::AngleAxisd(dR).angle();
}

struct SlipStats {
  double mean_deg_s = 0.0;  ///< mean true camera angular speed over the window
  double max_abs_cmd_neck = 0.0;
  double max_abs_cmd_eyes = 0.0;
};

/// Runs a lockstep sim and measures the left camera's angular speed between t0 and t1 (s).
inline SlipStats measure_slip(const app::Settings& s, const sim::TorsoScript& script, double t0,
                              double t1, std::uint64_t seed = 7) {
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), seed, script);
  sim.run_until(t0);
  SlipStats stats;
  Eigen::Matrix4d prev = sim.head().true_left_camera_pose();
  double turned = 0.0;
  while (sim.time_s() < t1) {
    const auto& r = sim.step();
    const Eigen::Matrix4d now = sim.head().true_left_camera_pose();
    turned += camera_turn(prev, now);
    prev = now;
    for (int i = 0; i < 3; ++i) {
      stats.max_abs_cmd_neck = std::max(stats.max_abs_cmd_neck, std::abs(double(r.cmd_deg_s[std::size_t(i)])));
      stats.max_abs_cmd_eyes = std::max(stats.max_abs_cmd_eyes, std::abs(double(r.cmd_deg_s[std::size_t(i + 3)])));
    }
  }
  stats.mean_deg_s = turned / (t1 - t0) * 180.0 / M_PI;
  return stats;
}

/// Wraps a transport; each fault switches on at its time (simulated ns; <0 = never).
class FaultyTransport final : public loop::Transport {
 public:
  explicit FaultyTransport(loop::Transport& inner) : inner_(inner) {}
  std::int64_t drop_positions_from_ns = -1;
  std::int64_t drop_status_from_ns = -1;
  std::int64_t drop_imu_from_ns = -1;
  std::int64_t bus_off_from_ns = -1;
  std::function<void(const hal::CanFrame&)> on_send;
  /// True: the frame is lost on the bus (the send reports ok, the boards never see it).
  std::function<bool(const hal::CanFrame&)> lose_send;
  /// Anything but ok: the send is refused with that result (nothing = TX queue full).
  std::function<hal::IoResult(const hal::CanFrame&)> send_result;
  /// True: the received frame is lost before the controller sees it.
  std::function<bool(const hal::CanFrame&)> lose_receive;
  /// True: `f` (filled by it) is received before the bus' own frames (foreign traffic, garbage).
  std::function<bool(hal::CanFrame& f)> inject_receive;
  /// Set: the IMU's bytes come from it instead (bytes written into the span, their count).
  std::function<std::size_t(std::span<std::uint8_t>)> replace_imu;

  hal::IoResult can_send(const hal::CanFrame& f) noexcept override {
    if (send_result) {
      if (const auto r = send_result(f); r != hal::IoResult::ok) return r;
    }
    if (on_send) on_send(f);
    if (lose_send && lose_send(f)) return hal::IoResult::ok;
    return inner_.can_send(f);
  }
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    return loop::each_frame(out, [this](hal::CanFrame& f) { return receive_one(f); });
  }
  const hal::CanBusStatus& can_status() const noexcept override {
    status_ = inner_.can_status();
    status_.bus_off = active(bus_off_from_ns);
    return status_;
  }
  std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept override {
    const auto n = inner_.imu_read(out, rx_time_ns);
    if (replace_imu) return n < 0 ? n : static_cast<std::ptrdiff_t>(replace_imu(out));
    return active(drop_imu_from_ns) ? 0 : n;
  }
  bool imu_write(std::span<const std::uint8_t> b) noexcept override { return inner_.imu_write(b); }
  void advance_to(std::int64_t t) noexcept override {
    now_ = t;
    inner_.advance_to(t);
  }

 private:
  /// One frame as the faults let it through: injected, or the bus' next one not lost.
  hal::IoResult receive_one(hal::CanFrame& f) noexcept {
    if (inject_receive && inject_receive(f)) return hal::IoResult::ok;
    for (;;) {
      const auto r = inner_.can_receive(f);
      if (r != hal::IoResult::ok) return r;
      const bool position = (f.id & 0x70F) == 0x101;
      const bool status = (f.id & 0x70F) == 0x103;
      if (lose_receive && lose_receive(f)) continue;
      if (!(position && active(drop_positions_from_ns)) && !(status && active(drop_status_from_ns))) {
        return r;
      }
    }
  }
  bool active(std::int64_t from) const { return from >= 0 && now_ >= from; }
  loop::Transport& inner_;
  std::int64_t now_ = 0;
  mutable hal::CanBusStatus status_{};
};

}  // namespace gazestab::test
