// At most a burst of event lines per window from one source (a head board), the rest counted
// and said in one line when the window ends: journald's RateLimitBurst / RateLimitIntervalSec,
// per source, so that a board resetting every second cannot flood the log.
#pragma once

#include <cstdint>

namespace gazestab::app {

class LineRateLimit {
 public:
  static constexpr int kBurst = 3;                                ///< lines per window
  static constexpr std::int64_t kWindowNs = 60'000'000'000;       ///< 60 s

  /// True if a line may be said at t_ns; false: it is counted as suppressed.
  bool allow(std::int64_t t_ns) {
    if (lines_ == 0 || t_ns - window_start_ns_ >= kWindowNs) {
      window_start_ns_ = t_ns;
      lines_ = 0;
    }
    if (lines_ < kBurst) {
      ++lines_;
      return true;
    }
    ++suppressed_;
    return false;
  }

  /// The lines suppressed in a window that has ended by t_ns (0 while it lasts), then forgets
  /// them.
  std::uint32_t take_suppressed(std::int64_t t_ns) {
    if (suppressed_ == 0 || t_ns - window_start_ns_ < kWindowNs) return 0;
    const std::uint32_t n = suppressed_;
    suppressed_ = 0;
    lines_ = 0;
    return n;
  }

 private:
  std::int64_t window_start_ns_ = 0;
  int lines_ = 0;
  std::uint32_t suppressed_ = 0;
};

}  // namespace gazestab::app
