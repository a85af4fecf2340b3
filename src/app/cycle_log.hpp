// The log that never blocks the loop: the control thread pushes one fixed-size record per cycle
// into a preallocated SPSC ring; an ordinary thread drains it, writes the timing log (CSV,
// columns in docs/timing-log.md), prints a one-line summary each period and one line for every
// change of phase, safe state or estimation source.
#pragma once

#include <fmt/format.h>

#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "app/line_rate_limit.hpp"
#include "app/timing_log_file.hpp"
#include "loop/controller.hpp"
#include "loop/fixed_rate.hpp"
#include "loop/spsc_ring.hpp"
#include "os/thread.hpp"

namespace gazestab::app {

struct LogRecord {
  loop::CycleReport report;
  std::int32_t wake_latency_ns = 0;
  std::int32_t compute_ns = 0;
  std::uint64_t overruns = 0;
};

class CycleLog {
 public:
  using Ring = loop::SpscRing<LogRecord>;

  /// Opens the timing log (`file.file` empty: none; its header anchors t_s at `anchor` and says
  /// `about`: the settings and the version), allocates a ring of `ring_records` (rounded up to a
  /// power of two: what the drain thread may fall behind by) and, with `keep_timing`, the
  /// histograms of copy_timing() (160 KiB: only a control socket reads them), and starts the
  /// drain thread. Throws std::runtime_error.
  CycleLog(const TimingLogSettings& file, const ClockAnchor& anchor, std::string about,
           double summary_period_s, bool print_summaries, est::Source configured_source,
           std::size_t ring_records, bool keep_timing);
  ~CycleLog();
  CycleLog(const CycleLog&) = delete;
  CycleLog& operator=(const CycleLog&) = delete;

  /// Real-time safe: never blocks; a full ring drops and counts.
  void push(const LogRecord& record) noexcept { ring_->push(record); }
  /// Drains what is left and joins the thread.
  void stop();
  std::uint64_t dropped() const noexcept { return ring_->dropped(); }
  std::size_t ring_capacity() const noexcept { return ring_->capacity(); }

  // From any thread but the control thread (the control socket's `log` and `status`).
  /// Starts the timing log in `csv_path` (an existing one rotated away, the header first; the
  /// size limit and rotation of the settings). Throws std::runtime_error (the path and the errno
  /// text) when it cannot, or while a log is open.
  void start_file(const std::string& csv_path);
  /// Closes the timing log; `csv_path`, when not empty, must be the open one. Throws
  /// std::runtime_error when no log (or another) is open.
  void stop_file(const std::string& csv_path);
  /// The open timing log's path; empty when none.
  std::string file() const;
  /// The wake-up latency and compute time of every record drained so far, their cycles and
  /// the overruns of the last (`out` unchanged without keep_timing).
  void copy_timing(loop::LoopTiming& out) const;

 private:
  /// Its thread's stack (not RLIMIT_STACK's 8 MiB, all resident under mlockall): each of the
  /// daemon's ordinary threads touched about 13 KiB, the control socket's serving commands.
  static constexpr std::size_t kStackBytes = 64u << 10;
  void drain_loop();
  void write(const LogRecord& r);
  void report_changes(const loop::CycleReport& r);
  /// One line when the stability guard trips, one when it retries (against last_).
  void report_guard(const est::GuardStatus& g) const;
  /// One line per head board event (a reset seen, given up, streaming again; at most
  /// LineRateLimit's burst per board and window, then one line with how many more) and per
  /// foreign commander appearing or going quiet.
  void report_boards(const loop::CycleReport& r);
  /// The board lines the rate limit held back in windows ended by t_ns, one line per board.
  void report_suppressed(std::int64_t t_ns);
  void report_encoders(const loop::CycleReport& r) const;
  void report_imu(const loop::SensorHealth& h) const;
  void summarize(const LogRecord& r);

  std::unique_ptr<Ring> ring_;
  mutable std::mutex mutex_;  ///< csv_, timing_: the drain thread and a control client
  std::unique_ptr<TimingLogFile> csv_;
  std::unique_ptr<loop::LoopTiming> timing_;  ///< null without keep_timing
  TimingLogSettings file_settings_;  ///< the size limit and rotation of every log started
  ClockAnchor anchor_;               ///< t_s = CLOCK_MONOTONIC - anchor_.monotonic_ns
  std::string about_;
  double summary_period_s_;
  bool print_summaries_;
  est::Source configured_;
  std::atomic<bool> stopping_{false};
  hal::Thread thread_;
  // Drain-thread state.
  bool first_ = true;
  loop::CycleReport last_{};
  std::int64_t first_t_ns_ = 0;
  std::int64_t next_summary_ns_ = 0;
  std::int32_t window_max_wake_ns_ = 0;
  std::int32_t window_max_compute_ns_ = 0;
  std::uint64_t window_cycles_ = 0;
  std::array<LineRateLimit, kNumHeadJoints> board_lines_{};
  fmt::memory_buffer row_;  ///< one CSV row, reused
};

}  // namespace gazestab::app
