#include "app/cycle_log.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace gazestab::app {
namespace {

const char* fallback_reason(const loop::CycleReport& r, est::Source configured) {
  if (r.source == configured) return "";
  return r.guard.state == est::GuardState::open_loop ? ": stability guard" : ": IMU stale";
}

const char* guard_action(est::GuardState state) {
  switch (state) {
    case est::GuardState::fallen_back: return "latency compensation off until the retry";
    case est::GuardState::locked: return "latency compensation off for good (its retries tripped too)";
    case est::GuardState::open_loop:
      return "the residual is no longer fed back, for good (the robust mode shook too)";
    case est::GuardState::off:
    case est::GuardState::watching: break;
  }
  return "?";
}

constexpr const char* kCsvHeader =
    "cycle,t_s,wake_latency_us,compute_us,overruns,phase,safe,source,"
    "x_fp_x,x_fp_y,x_fp_z,v_fp_x,v_fp_y,v_fp_z,w_fp_x,w_fp_y,w_fp_z,"
    "cmd_neck_pitch,cmd_neck_roll,cmd_neck_yaw,cmd_eyes_tilt,cmd_eyes_version,cmd_eyes_vergence,"
    "q_torso_yaw,q_torso_roll,q_torso_pitch,q_neck_pitch,q_neck_roll,q_neck_yaw,"
    "q_eyes_tilt,q_eyes_version,q_eyes_vergence,can_frames,imu_samples\n";

}  // namespace

CycleLog::CycleLog(const std::string& csv_path, double summary_period_s, bool print_summaries,
                   est::Source configured_source)
    : ring_(std::make_unique<Ring>()),
      summary_period_s_(summary_period_s),
      print_summaries_(print_summaries),
      configured_(configured_source) {
  if (!csv_path.empty()) {
    csv_ = std::fopen(csv_path.c_str(), "w");
    if (csv_ == nullptr) throw std::runtime_error(csv_path + ": cannot open the timing log");
    std::fputs(kCsvHeader, csv_);
  }
  thread_ = std::thread([this] { drain_loop(); });
}

CycleLog::~CycleLog() {
  stop();
  if (csv_ != nullptr) std::fclose(csv_);
}

void CycleLog::stop() {
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
}

void CycleLog::drain_loop() {
  LogRecord record;
  for (;;) {
    const bool last_pass = stopping_.load();
    while (ring_->pop(record)) write(record);
    if (last_pass) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (csv_ != nullptr) std::fflush(csv_);
}

void CycleLog::write(const LogRecord& r) {
  const auto& c = r.report;
  report_changes(c);
  summarize(r);
  if (csv_ == nullptr) return;
  fmt::print(csv_, "{},{:.6f},{:.1f},{:.1f},{},{},{},{},", c.cycle,
             static_cast<double>(c.t_ns - first_t_ns_) * 1e-9, r.wake_latency_ns / 1e3,
             r.compute_ns / 1e3, r.overruns, static_cast<int>(c.phase), static_cast<int>(c.safe),
             est::to_string(c.source));
  fmt::print(csv_, "{:.5f},{:.5f},{:.5f},", c.x_fp[0], c.x_fp[1], c.x_fp[2]);
  for (const float v : c.x_fp_dot) fmt::print(csv_, "{:.5f},", v);
  for (const float v : c.cmd_deg_s) fmt::print(csv_, "{:.4f},", v);
  for (const float v : c.q_deg) fmt::print(csv_, "{:.4f},", v);
  fmt::print(csv_, "{},{}\n", c.can_frames, c.imu_samples);
}

void CycleLog::report_changes(const loop::CycleReport& r) {
  if (first_) {
    first_t_ns_ = r.t_ns;
    next_summary_ns_ = r.t_ns + static_cast<std::int64_t>(summary_period_s_ * 1e9);
  }
  if (first_ || r.phase != last_.phase) fmt::print("gazestab: {}\n", loop::to_string(r.phase));
  // last_ starts as a default report (safe = starting), so a loop that stabilizes from its very
  // first cycle (kFF needs no IMU calibration) still says so.
  if (r.safe != last_.safe && r.phase == loop::Phase::running) {
    if (r.safe == loop::SafeReason::none) {
      fmt::print("gazestab: stabilizing ({})\n", est::to_string(r.source));
    } else {
      fmt::print("gazestab: every velocity reference zero: {}\n", loop::to_string(r.safe));
    }
  }
  if (!first_ && r.source != last_.source && r.safe == loop::SafeReason::none) {
    fmt::print("gazestab: estimation source {} (configured {}){}\n", est::to_string(r.source),
               est::to_string(configured_), fallback_reason(r, configured_));
  }
  report_guard(r.guard);
  report_boards(r);
  first_ = false;
  last_ = r;
  std::fflush(stdout);
}

void CycleLog::report_guard(const est::GuardStatus& g) const {
  if (g.trips != last_.guard.trips) {
    fmt::print("gazestab: stability guard: the neck is in a limit cycle (trip {}): {}\n", g.trips,
               guard_action(g.state));
  }
  if (g.retries != last_.guard.retries) {
    fmt::print("gazestab: stability guard: retry {} with the latency horizon x{:.2f}\n", g.retries,
               g.horizon_scale);
  }
}

void CycleLog::report_boards(const loop::CycleReport& r) const {
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto& b = r.boards[static_cast<std::size_t>(i)];
    const auto& was = last_.boards[static_cast<std::size_t>(i)];
    const auto joint = name(static_cast<Joint>(kNumTorsoJoints + i));
    if (b.resets != was.resets) {
      fmt::print("gazestab: head board {}: {}: re-enabling\n", joint, loop::to_string(b.last_restart));
    }
    if (b.failures > 0 && was.failures == 0) {
      fmt::print("gazestab: head board {}: no velocity mode within its enable retries: retrying after "
                 "a back-off while it is heard\n", joint);
    }
    if (b.reenables != was.reenables) fmt::print("gazestab: head board {}: streaming again\n", joint);
  }
  for (int g = 0; g < loop::kNumHeadGroups; ++g) {
    const auto k = static_cast<std::size_t>(g);
    const auto group = loop::to_string(static_cast<loop::HeadGroup>(g));
    if (r.foreign_active[k] && !last_.foreign_active[k]) {
      const auto& f = r.foreign[k];
      fmt::print("gazestab: another host commands the {} ({} to {}): not commanding it until its "
                 "frames stop\n", group, icub_can::command_name(f.command), name(static_cast<Joint>(f.joint)));
    } else if (!r.foreign_active[k] && last_.foreign_active[k]) {
      fmt::print("gazestab: the {}'s foreign commands stopped: commanding it again\n", group);
    }
  }
}

void CycleLog::summarize(const LogRecord& r) {
  window_max_wake_ns_ = std::max(window_max_wake_ns_, r.wake_latency_ns);
  window_max_compute_ns_ = std::max(window_max_compute_ns_, r.compute_ns);
  ++window_cycles_;
  if (r.report.t_ns < next_summary_ns_) return;
  if (print_summaries_) {
    const auto& c = r.report;
    fmt::print(
        "t {:6.1f} s  cycles {:5}  overruns {}  wake max {:6.1f} us  compute max {:5.1f} us  "
        "{} / {}  x_fp ({:.3f} {:.3f} {:.3f})  cmd neck ({:.1f} {:.1f} {:.1f}) eyes ({:.1f} "
        "{:.1f} {:.1f}) deg/s  guard {} (trips {}, retries {})  log dropped {}\n",
        static_cast<double>(c.t_ns - first_t_ns_) * 1e-9, window_cycles_, r.overruns,
        window_max_wake_ns_ / 1e3, window_max_compute_ns_ / 1e3, loop::to_string(c.phase),
        c.safe == loop::SafeReason::none ? est::to_string(c.source) : loop::to_string(c.safe),
        c.x_fp[0], c.x_fp[1], c.x_fp[2], c.cmd_deg_s[0], c.cmd_deg_s[1], c.cmd_deg_s[2],
        c.cmd_deg_s[3], c.cmd_deg_s[4], c.cmd_deg_s[5], est::to_string(c.guard.state),
        c.guard.trips, c.guard.retries, ring_->dropped());
    std::fflush(stdout);
  }
  next_summary_ns_ += static_cast<std::int64_t>(summary_period_s_ * 1e9);
  window_max_wake_ns_ = 0;
  window_max_compute_ns_ = 0;
  window_cycles_ = 0;
}

}  // namespace gazestab::app
