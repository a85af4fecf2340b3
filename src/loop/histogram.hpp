// A cyclictest-style latency histogram: fixed 1-us bins, an overflow count, exact min/max/mean.
// Recording is O(1), allocation-free and real-time safe.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>

namespace gazestab::loop {

template <std::size_t Bins>
class Histogram {
 public:
  /// Records one sample in ns; negative samples count as 0.
  void record_ns(std::int64_t ns) noexcept {
    const std::int64_t v = std::max<std::int64_t>(ns, 0);
    const auto bin = static_cast<std::uint64_t>(v / 1000);
    if (bin < Bins) {
      ++bins_[static_cast<std::size_t>(bin)];  // below Bins: fits a 32-bit size_t (armhf)
    } else {
      ++overflow_;
    }
    ++count_;
    sum_ns_ += v;
    min_ns_ = std::min(min_ns_, v);
    max_ns_ = std::max(max_ns_, v);
  }

  std::uint64_t count() const noexcept { return count_; }
  std::uint64_t overflow() const noexcept { return overflow_; }
  double min_us() const noexcept { return count_ ? static_cast<double>(min_ns_) / 1e3 : 0.0; }
  double max_us() const noexcept { return count_ ? static_cast<double>(max_ns_) / 1e3 : 0.0; }
  double mean_us() const noexcept {
    return count_ ? static_cast<double>(sum_ns_) / 1e3 / static_cast<double>(count_) : 0.0;
  }
  /// Upper edge of the bin holding quantile p (0..1), in us; samples past the last bin report
  /// the exact maximum, so a tail beyond the histogram is never understated.
  double percentile_us(double p) const noexcept {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(p * static_cast<double>(count_ - 1)) + 1;
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < Bins; ++i) {
      seen += bins_[i];
      if (seen >= rank) return std::min(static_cast<double>(i + 1), max_us());
    }
    return max_us();
  }
  const std::array<std::uint64_t, Bins>& bins() const noexcept { return bins_; }

 private:
  std::array<std::uint64_t, Bins> bins_{};
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t sum_ns_ = 0;
  std::int64_t min_ns_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t max_ns_ = 0;
};

/// 0..9999 us in 1-us bins, as `cyclictest -h 10000`.
using LatencyHistogram = Histogram<10000>;

}  // namespace gazestab::loop
