// The timing log's file: opened with a header that anchors its times to the wall clock, kept
// under a size limit by rotation (FILE -> FILE.1 -> ... -> FILE.<keep_files>), and an existing
// log is rotated away at start, never overwritten. Written by the log thread only.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace gazestab::app {

struct TimingLogSettings {
  std::string file;            ///< empty: no timing log
  double max_file_mb = 100.0;  ///< rotate when a file passes this size; 0 = never during a run
  int keep_files = 5;          ///< rotated files kept (FILE.1 newest); the oldest beyond is removed
};

/// Both clocks read at one instant: t_s in the log is CLOCK_MONOTONIC minus monotonic_ns, so a
/// row's wall-clock time is realtime_ns + t_s.
struct ClockAnchor {
  std::int64_t realtime_ns = 0;
  std::int64_t monotonic_ns = 0;
};

/// "# gazestab timing log: anchor realtime 2026-12-22T03:50:00.123456789Z (...), monotonic
/// 123.456789012 s; <about>; part N" (one line, then the CSV header).
std::string anchor_line(const ClockAnchor& anchor, std::string_view about, int part);

class TimingLogFile {
 public:
  /// Rotates a non-empty `settings.file` away, opens it and writes the header and `csv_header`.
  /// Throws std::runtime_error naming the file and the errno text.
  TimingLogFile(const TimingLogSettings& settings, const ClockAnchor& anchor, std::string about,
                std::string csv_header);
  ~TimingLogFile();
  TimingLogFile(const TimingLogFile&) = delete;
  TimingLogFile& operator=(const TimingLogFile&) = delete;

  /// Appends one row; past the size limit, rotates and goes on in a new part. A failed write or
  /// rotation is counted and said once (the control loop never waits on the log).
  void write(std::string_view row);
  void flush();
  std::uint64_t write_errors() const noexcept { return write_errors_; }
  int part() const noexcept { return part_; }
  const std::string& path() const noexcept { return settings_.file; }

 private:
  void open();
  void append(std::string_view text);
  void count_write_error();
  void rotate_existing() const;

  TimingLogSettings settings_;
  ClockAnchor anchor_;
  std::string about_;
  std::string csv_header_;
  std::FILE* file_ = nullptr;
  std::uint64_t bytes_ = 0;
  std::uint64_t write_errors_ = 0;
  int part_ = 0;
};

}  // namespace gazestab::app
