// The log that never blocks the loop: the control thread pushes one fixed-size record per cycle
// into a preallocated SPSC ring; an ordinary thread drains it, writes the timing log (CSV,
// columns in docs/timing-log.md), prints a one-line summary each period and one line for every
// change of phase, safe state or estimation source.
#pragma once

#include <fmt/format.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "app/timing_log_file.hpp"
#include "loop/controller.hpp"
#include "loop/spsc_ring.hpp"

namespace gazestab::app {

struct LogRecord {
  loop::CycleReport report;
  std::int32_t wake_latency_ns = 0;
  std::int32_t compute_ns = 0;
  std::uint64_t overruns = 0;
};

class CycleLog {
 public:
  static constexpr std::size_t kCapacity = 8192;  ///< 8 s at 1 kHz
  using Ring = loop::SpscRing<LogRecord, kCapacity>;

  /// Opens the timing log (`file.file` empty: none; its header anchors t_s at `anchor` and says
  /// `about`: the settings and the version) and starts the drain thread. Throws
  /// std::runtime_error.
  CycleLog(const TimingLogSettings& file, const ClockAnchor& anchor, std::string about,
           double summary_period_s, bool print_summaries, est::Source configured_source);
  ~CycleLog();
  CycleLog(const CycleLog&) = delete;
  CycleLog& operator=(const CycleLog&) = delete;

  /// Real-time safe: never blocks; a full ring drops and counts.
  void push(const LogRecord& record) noexcept { ring_->push(record); }
  /// Drains what is left and joins the thread.
  void stop();
  std::uint64_t dropped() const noexcept { return ring_->dropped(); }

 private:
  void drain_loop();
  void write(const LogRecord& r);
  void report_changes(const loop::CycleReport& r);
  /// One line when the stability guard trips, one when it retries (against last_).
  void report_guard(const est::GuardStatus& g) const;
  /// One line per head board event (a reset seen, given up, streaming again) and per foreign
  /// commander appearing or going quiet.
  void report_boards(const loop::CycleReport& r) const;
  void report_encoders(const loop::CycleReport& r) const;
  void report_imu(const loop::SensorHealth& h) const;
  void summarize(const LogRecord& r);

  std::unique_ptr<Ring> ring_;
  std::unique_ptr<TimingLogFile> csv_;
  std::int64_t anchor_ns_;  ///< t_s = CLOCK_MONOTONIC - this
  double summary_period_s_;
  bool print_summaries_;
  est::Source configured_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
  // Drain-thread state.
  bool first_ = true;
  loop::CycleReport last_{};
  std::int64_t first_t_ns_ = 0;
  std::int64_t next_summary_ns_ = 0;
  std::int32_t window_max_wake_ns_ = 0;
  std::int32_t window_max_compute_ns_ = 0;
  std::uint64_t window_cycles_ = 0;
  fmt::memory_buffer row_;  ///< one CSV row, reused
};

}  // namespace gazestab::app
