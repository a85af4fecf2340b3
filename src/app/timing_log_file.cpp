#include "app/timing_log_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "common/message.hpp"
#include "common/seconds_text.hpp"

namespace gazestab::app {
namespace {

namespace fs = std::filesystem;

std::string rotated_name(const std::string& file, int n) { return fmt::format("{}.{}", file, n); }

std::string utc_iso8601(std::int64_t realtime_ns) {
  const std::time_t seconds = static_cast<std::time_t>(realtime_ns / 1'000'000'000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  return fmt::format("{}.{:09d}Z", text, realtime_ns % 1'000'000'000);
}

}  // namespace

std::string anchor_line(const ClockAnchor& anchor, std::string_view about, int part) {
  return fmt::format("# gazestab timing log: anchor realtime {} ({} s), monotonic {} s; {}; part {}\n",
                     utc_iso8601(anchor.realtime_ns), seconds_text(anchor.realtime_ns), seconds_text(anchor.monotonic_ns),
                     about, part);
}

TimingLogFile::TimingLogFile(const TimingLogSettings& settings, const ClockAnchor& anchor, std::string about,
                             std::string csv_header)
    : settings_(settings), anchor_(anchor), about_(std::move(about)), csv_header_(std::move(csv_header)) {
  rotate_existing();
  open();
}

TimingLogFile::~TimingLogFile() {
  if (file_ != nullptr) std::fclose(file_);
}

/// FILE.<keep-1> -> FILE.<keep>, ..., FILE -> FILE.1; an empty FILE is simply reused.
void TimingLogFile::rotate_existing() const {
  std::error_code ec;
  const auto& file = settings_.file;
  // Only a regular file is rotated (a device such as /dev/null or a FIFO is written as it is).
  if (!fs::is_regular_file(file, ec) || fs::file_size(file, ec) == 0) return;
  fs::remove(rotated_name(file, settings_.keep_files), ec);
  for (int n = settings_.keep_files - 1; n >= 1; --n) {
    if (fs::exists(rotated_name(file, n), ec)) fs::rename(rotated_name(file, n), rotated_name(file, n + 1), ec);
  }
  fs::rename(file, rotated_name(file, 1), ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot rotate the timing log away: {}", file, ec.message()));
}

void TimingLogFile::open() {
  file_ = std::fopen(settings_.file.c_str(), "we");
  if (file_ == nullptr) {
    throw std::runtime_error(fmt::format("{}: cannot open the timing log: {}", settings_.file, std::strerror(errno)));
  }
  ++part_;
  const std::string header = anchor_line(anchor_, about_, part_) + csv_header_;
  bytes_ = 0;
  append(header);
}

void TimingLogFile::append(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    count_write_error();
    return;
  }
  bytes_ += text.size();
}

void TimingLogFile::count_write_error() {
  if (write_errors_++ == 0) {
    say_to_stderr(Priority::error, "gazestab: {}: timing log write failed: {}", settings_.file, std::strerror(errno));
  }
}

void TimingLogFile::write(std::string_view row) {
  if (file_ == nullptr) return;
  append(row);
  if (settings_.max_file_mb > 0.0 && static_cast<double>(bytes_) > settings_.max_file_mb * 1e6) {
    std::fclose(file_);
    file_ = nullptr;
    try {
      rotate_existing();
      open();
    } catch (const std::runtime_error& e) {
      ++write_errors_;
      say_to_stderr(Priority::error, "gazestab: {}; the timing log stops here", e.what());
    }
  }
}

void TimingLogFile::flush() {
  if (file_ != nullptr && std::fflush(file_) != 0) count_write_error();
}

}  // namespace gazestab::app
