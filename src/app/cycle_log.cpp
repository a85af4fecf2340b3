#include "app/cycle_log.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <thread>
#include <utility>

#include "common/message.hpp"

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

bool needs_imu(est::Source source) { return source == est::Source::ifb || source == est::Source::fused; }

constexpr const char* kCsvHeader =
    "cycle,t_s,wake_latency_us,compute_us,overruns,phase,safe,source,"
    "x_fp_x,x_fp_y,x_fp_z,v_fp_x,v_fp_y,v_fp_z,w_fp_x,w_fp_y,w_fp_z,"
    "cmd_neck_pitch,cmd_neck_roll,cmd_neck_yaw,cmd_eyes_tilt,cmd_eyes_version,cmd_eyes_vergence,"
    "q_torso_yaw,q_torso_roll,q_torso_pitch,q_neck_pitch,q_neck_roll,q_neck_yaw,"
    "q_eyes_tilt,q_eyes_version,q_eyes_vergence,can_frames,imu_samples\n";

}  // namespace

CycleLog::CycleLog(const TimingLogSettings& file, const ClockAnchor& anchor, std::string about,
                   double summary_period_s, bool print_summaries, est::Source configured_source,
                   std::size_t ring_records, bool keep_timing)
    : ring_(std::make_unique<Ring>(ring_records)),
      timing_(keep_timing ? std::make_unique<loop::LoopTiming>() : nullptr),
      file_settings_(file),
      anchor_(anchor),
      about_(std::move(about)),
      summary_period_s_(summary_period_s),
      print_summaries_(print_summaries && summary_period_s > 0.0),
      configured_(configured_source) {
  if (!file.file.empty()) start_file(file.file);
  thread_ = hal::Thread(kStackBytes, [this] { drain_loop(); });
}

CycleLog::~CycleLog() { stop(); }

void CycleLog::start_file(const std::string& csv_path) {
  const std::lock_guard lock(mutex_);
  if (csv_) throw std::runtime_error("a timing log is open already: " + csv_->path());
  TimingLogSettings settings = file_settings_;
  settings.file = csv_path;
  csv_ = std::make_unique<TimingLogFile>(settings, anchor_, about_, kCsvHeader);
}

void CycleLog::stop_file(const std::string& csv_path) {
  const std::lock_guard lock(mutex_);
  if (!csv_) throw std::runtime_error("no timing log is open");
  if (!csv_path.empty() && csv_path != csv_->path()) {
    throw std::runtime_error("the open timing log is " + csv_->path() + ", not " + csv_path);
  }
  csv_->flush();
  const bool failed = csv_->write_errors() > 0;
  const std::string path = csv_->path();
  csv_.reset();
  if (failed) throw std::runtime_error(path + ": the timing log had write errors (said when they happened)");
}

std::string CycleLog::file() const {
  const std::lock_guard lock(mutex_);
  return csv_ ? csv_->path() : std::string();
}

void CycleLog::copy_timing(loop::LoopTiming& out) const {
  const std::lock_guard lock(mutex_);
  if (timing_) out = *timing_;  // no temporary: a LoopTiming is 160 KiB, more than a thread's stack
}

void CycleLog::stop() {
  stopping_.store(true);
  thread_.join();
}

void CycleLog::drain_loop() {
  LogRecord record;
  for (;;) {
    const bool last_pass = stopping_.load();
    {
      const std::lock_guard lock(mutex_);
      while (ring_->pop(record)) write(record);
    }
    if (last_pass) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  report_suppressed(std::numeric_limits<std::int64_t>::max());
  const std::lock_guard lock(mutex_);
  if (csv_) csv_->flush();
}

void CycleLog::write(const LogRecord& r) {
  const auto& c = r.report;
  configured_ = c.configured;
  report_changes(c);
  summarize(r);
  if (timing_) {
    timing_->wakeup.record_ns(r.wake_latency_ns);
    timing_->compute.record_ns(r.compute_ns);
    ++timing_->cycles;
    timing_->overruns = r.overruns;
  }
  if (!csv_) return;
  row_.clear();
  auto out = std::back_inserter(row_);
  fmt::format_to(out, "{},{:.6f},{:.1f},{:.1f},{},{},{},{},", c.cycle,
                 static_cast<double>(c.t_ns - anchor_.monotonic_ns) * 1e-9, r.wake_latency_ns / 1e3, r.compute_ns / 1e3,
                 r.overruns, static_cast<int>(c.phase), static_cast<int>(c.safe), est::to_string(c.source));
  fmt::format_to(out, "{:.5f},{:.5f},{:.5f},", c.x_fp[0], c.x_fp[1], c.x_fp[2]);
  for (const float v : c.x_fp_dot) fmt::format_to(out, "{:.5f},", v);
  for (const float v : c.cmd_deg_s) fmt::format_to(out, "{:.4f},", v);
  for (const float v : c.q_deg) fmt::format_to(out, "{:.4f},", v);
  fmt::format_to(out, "{},{}\n", c.can_frames, c.imu_samples);
  csv_->write(std::string_view(row_.data(), row_.size()));
}

void CycleLog::report_changes(const loop::CycleReport& r) {
  if (first_) {
    first_t_ns_ = r.t_ns;
    next_summary_ns_ = r.t_ns + static_cast<std::int64_t>(summary_period_s_ * 1e9);
  }
  if (first_ || r.phase != last_.phase) say(Priority::info, "gazestab: {}", loop::to_string(r.phase));
  // last_ starts as a default report (safe = starting), so a loop that stabilizes from its very
  // first cycle (kFF needs no IMU calibration) still says so.
  if (r.safe != last_.safe && r.phase == loop::Phase::running) {
    if (r.safe == loop::SafeReason::none) {
      say(Priority::info, "gazestab: stabilizing ({})", est::to_string(r.source));
    } else {
      say(Priority::warning, "gazestab: every velocity reference zero: {}", loop::to_string(r.safe));
    }
  }
  if (!first_ && r.source != last_.source && r.safe == loop::SafeReason::none) {
    say(r.source == configured_ ? Priority::info : Priority::warning, "gazestab: estimation source {} (configured {}){}", est::to_string(r.source),
               est::to_string(configured_), fallback_reason(r, configured_));
  }
  report_guard(r.guard);
  report_boards(r);
  report_encoders(r);
  report_imu(r.sensors);
  first_ = false;
  last_ = r;
}

void CycleLog::report_guard(const est::GuardStatus& g) const {
  if (g.trips != last_.guard.trips) {
    say(Priority::warning, "gazestab: stability guard: the neck is in a limit cycle (trip {}): {}", g.trips,
               guard_action(g.state));
  }
  if (g.retries != last_.guard.retries) {
    say(Priority::info, "gazestab: stability guard: retry {} with the latency horizon x{:.2f}{}", g.retries,
               g.horizon_scale,
               g.rearms != last_.guard.rearms ? " (early: the sensing latency has settled away from the trip's)" : "");
  }
}

void CycleLog::report_suppressed(std::int64_t t_ns) {
  for (int i = 0; i < kNumHeadJoints; ++i) {
    if (const auto n = board_lines_[static_cast<std::size_t>(i)].take_suppressed(t_ns)) {
      say(Priority::warning, "gazestab: head board {}: {} more events within {} s of its last lines, not said one by one "
                 "(its counters have them)", name(static_cast<Joint>(kNumTorsoJoints + i)), n,
                 LineRateLimit::kWindowNs / 1'000'000'000);
    }
  }
}

void CycleLog::report_boards(const loop::CycleReport& r) {
  report_suppressed(r.t_ns);
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& b = r.boards[k];
    const auto& was = last_.boards[k];
    const auto joint = name(static_cast<Joint>(kNumTorsoJoints + i));
    if (b.resets != was.resets && board_lines_[k].allow(r.t_ns)) {
      say(Priority::warning, "gazestab: head board {}: {}: re-enabling", joint, loop::to_string(b.last_restart));
    }
    if (b.failures > 0 && was.failures == 0 && board_lines_[k].allow(r.t_ns)) {
      say(Priority::warning, "gazestab: head board {}: no velocity mode within its enable retries: retrying after "
                 "a back-off while it is heard", joint);
    }
    if (b.reenables != was.reenables && board_lines_[k].allow(r.t_ns)) {
      say(Priority::info, "gazestab: head board {}: streaming again", joint);
    }
  }
  if (r.implausible.trips != last_.implausible.trips) {
    const auto& m = r.implausible;
    say(Priority::warning, "gazestab: head joint {} moves at {:.1f} deg/s where our commands give {:.1f} deg/s: "
               "re-enabling its board (scale check)",
               name(static_cast<Joint>(kNumTorsoJoints + m.head_joint)), m.measured_deg_s, m.expected_deg_s);
  }
  for (int g = 0; g < loop::kNumHeadGroups; ++g) {
    const auto k = static_cast<std::size_t>(g);
    const auto group = loop::to_string(static_cast<loop::HeadGroup>(g));
    if (r.foreign_active[k] && !last_.foreign_active[k]) {
      const auto& f = r.foreign[k];
      say(Priority::warning, "gazestab: another host commands the {} ({} to {}): not commanding it until its "
                 "frames stop", group, icub_can::command_name(f.command), name(static_cast<Joint>(f.joint)));
    } else if (!r.foreign_active[k] && last_.foreign_active[k]) {
      say(Priority::info, "gazestab: the {}'s foreign commands stopped: commanding it again", group);
    }
  }
}

void CycleLog::report_encoders(const loop::CycleReport& r) const {
  const auto& h = r.sensors;
  const unsigned changed = static_cast<unsigned>(h.implausible_encoders ^ last_.sensors.implausible_encoders);
  for (int j = 0; j < kNumJoints; ++j) {
    if ((changed & (1U << j)) == 0) continue;
    const auto joint = kJointNames[static_cast<std::size_t>(j)];
    if ((h.implausible_encoders & (1U << j)) != 0) {
      say(Priority::warning, "gazestab: encoder {}: positions implausible (outside the limits or jumping), rejected", joint);
    } else {
      say(Priority::info, "gazestab: encoder {}: positions plausible again", joint);
    }
  }
  if (h.encoder_reanchors != last_.sensors.encoder_reanchors) {
    say(Priority::warning, "gazestab: encoder {}: re-anchored at {:.2f} deg (a jump that stayed consistent for the settle time)",
               kJointNames[h.reanchored_joint], r.q_deg[h.reanchored_joint]);
  }
}

void CycleLog::report_imu(const loop::SensorHealth& h) const {
  const auto& was = last_.sensors;
  if (h.imu_port_open != was.imu_port_open) {
    if (h.imu_port_open) {
      say(Priority::info, "gazestab: IMU: port open");
    } else {
      say(Priority::warning, "gazestab: IMU: port not open; waiting for it ({} {})", est::to_string(configured_),
                 needs_imu(configured_) ? "needs it" : "runs without it");
    }
  }
  if (h.imu_config_failures != was.imu_config_failures) {
    say(Priority::warning, "gazestab: IMU: configuration failed at {}: {} (failure {}); retrying in {:.1f} s",
               xsens::step_name(h.imu_failed_step), xsens::failure_text(h.imu_failure, h.imu_device_error),
               h.imu_config_failures, static_cast<double>(h.imu_retry_ns) * 1e-9);
  }
  if (h.gyro_implausible != was.gyro_implausible) {
    if (h.gyro_implausible) {
      say(Priority::warning, "gazestab: IMU: gyro sample rejected (beyond the range or not finite); the IMU counts as stale");
    } else {
      say(Priority::info, "gazestab: IMU: gyro samples plausible again");
    }
  }
  if (h.imu_garbled && !was.imu_garbled) {
    say(Priority::warning, "gazestab: IMU: bytes arrive but only checksum failures, no valid message for {:.0f} s: "
               "is the baud rate ([imu] baud) the MTx's?",
               static_cast<double>(loop::kImuGarbledNs) * 1e-9);
  }
  if (!h.imu_garbled && was.imu_garbled) say(Priority::info, "gazestab: IMU: valid messages again");
}

void CycleLog::summarize(const LogRecord& r) {
  if (!print_summaries_) return;
  window_max_wake_ns_ = std::max(window_max_wake_ns_, r.wake_latency_ns);
  window_max_compute_ns_ = std::max(window_max_compute_ns_, r.compute_ns);
  ++window_cycles_;
  if (r.report.t_ns < next_summary_ns_) return;
  {
    const auto& c = r.report;
    say(Priority::info,
        "t {:6.1f} s  cycles {:5}  overruns {}  wake max {:6.1f} us  compute max {:5.1f} us  "
        "{} / {}  x_fp ({:.3f} {:.3f} {:.3f})  cmd neck ({:.1f} {:.1f} {:.1f}) eyes ({:.1f} "
        "{:.1f} {:.1f}) deg/s  guard {} (trips {}, retries {})  log dropped {}",
        static_cast<double>(c.t_ns - first_t_ns_) * 1e-9, window_cycles_, r.overruns,
        window_max_wake_ns_ / 1e3, window_max_compute_ns_ / 1e3, loop::to_string(c.phase),
        c.safe == loop::SafeReason::none ? est::to_string(c.source) : loop::to_string(c.safe),
        c.x_fp[0], c.x_fp[1], c.x_fp[2], c.cmd_deg_s[0], c.cmd_deg_s[1], c.cmd_deg_s[2],
        c.cmd_deg_s[3], c.cmd_deg_s[4], c.cmd_deg_s[5], est::to_string(c.guard.state),
        c.guard.trips, c.guard.retries, ring_->dropped());
  }
  next_summary_ns_ += static_cast<std::int64_t>(summary_period_s_ * 1e9);
  window_max_wake_ns_ = 0;
  window_max_compute_ns_ = 0;
  window_cycles_ = 0;
}

}  // namespace gazestab::app
