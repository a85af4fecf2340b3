// The IMU byte stream turned into gyro samples: the Xsens parser and MTData decoder, drained
// each cycle. A sample beyond the gyro's range or not finite is rejected (counted, not kept: the
// IMU then goes stale). Bytes that arrive without a single valid message among them for a while
// are a garbled stream (a wrong baud rate: only checksum failures). Pure and real-time safe; fed
// by whatever transport carries the bytes.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <span>

#include "loop/stamp.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::loop {

class ImuInput {
 public:
  /// `gyro_range_rad_s`: a sample component beyond it (or not finite) is rejected.
  ImuInput(const xsens::MtDataLayout& layout, double gyro_range_rad_s)
      : decoder_(layout), gyro_range_rad_s_(gyro_range_rad_s) {}

  /// Feeds received bytes that arrived at `rx_ns`; keeps the newest gyro sample, stamped with
  /// the arrival of the chunk that completed it. Messages that are not
  /// MTData (acks while configuring) are handed to `on_other` (a callable taking MtMessage).
  template <typename OnOther>
  void feed(std::span<const std::uint8_t> bytes, std::int64_t rx_ns, OnOther&& on_other) noexcept {
    if (bytes.empty()) return;
    parser_.feed(bytes);
    xsens::MtMessage message;
    bool any_message = false;
    while (parser_.next(message)) {
      any_message = true;
      if (decoder_.decode(message, sample_) == xsens::MtDataDecoder::Result::sample) {
        const auto& gyr = sample_.gyr;
        take(Eigen::Vector3f(gyr[0], gyr[1], gyr[2]).cast<double>(), rx_ns);
      } else {
        on_other(message);
      }
    }
    if (any_message) {
      garbage_since_ns_ = kNever;
    } else if (garbage_since_ns_ == kNever) {
      garbage_since_ns_ = rx_ns;
    }
    last_bytes_ns_ = rx_ns;
  }

  /// A new byte stream (the port re-opened): the garbled episode of the old one is over (the
  /// parser resynchronises on its own; its counts stay monotonic); the last sample ages out.
  void restart_stream() noexcept {
    garbage_since_ns_ = kNever;
    last_bytes_ns_ = kNever;
  }

  /// Bytes have kept arriving for at least `window_ns` without one valid message among them.
  bool garbled(std::int64_t window_ns) const noexcept {
    return garbage_since_ns_ != kNever && last_bytes_ns_ - garbage_since_ns_ >= window_ns;
  }
  /// The latest decoded sample was rejected (beyond the range or not finite).
  bool gyro_implausible() const noexcept { return implausible_; }
  std::uint64_t rejected_samples() const noexcept { return rejected_; }

  /// Number of samples since the last call (and resets it).
  std::uint32_t take_new_samples() noexcept {
    const auto n = new_samples_;
    new_samples_ = 0;
    return n;
  }
  const Eigen::Vector3d& w_S() const noexcept { return w_S_; }
  std::int64_t stamp_ns() const noexcept { return stamp_ns_; }
  /// The latest sample is younger than `timeout_ns` and none was rejected within it: a rejected
  /// sample makes the IMU stale at once (iFB zeroes, fused falls back, in that very cycle).
  bool fresh(std::int64_t now_ns, std::int64_t timeout_ns) const noexcept {
    return now_ns - stamp_ns_ <= timeout_ns && now_ns - rejected_ns_ > timeout_ns;
  }
  const xsens::MtParserStats& parser_stats() const noexcept { return parser_.stats(); }
  const xsens::MtDataStats& data_stats() const noexcept { return decoder_.stats(); }

 private:
  void take(const Eigen::Vector3d& w, std::int64_t rx_ns) noexcept {
    // !(|w| <= range) is also true for NaN.
    implausible_ = !(w.cwiseAbs().maxCoeff() <= gyro_range_rad_s_) || !w.allFinite();
    if (implausible_) {
      ++rejected_;
      rejected_ns_ = rx_ns;
      return;
    }
    w_S_ = w;
    stamp_ns_ = rx_ns;
    ++new_samples_;
  }

  xsens::MtParser parser_{xsens::MAXSHORTDATALEN};
  xsens::MtDataDecoder decoder_;
  /// The decoder's output, kept rather than zeroed for each chunk: it writes the layout's fields
  /// of every sample it returns (a gyro outside the layout stays zero).
  xsens::MtSample sample_{};
  double gyro_range_rad_s_;
  bool implausible_ = false;
  std::uint64_t rejected_ = 0;
  std::int64_t rejected_ns_ = kNever;  ///< when the latest rejected sample arrived
  std::int64_t garbage_since_ns_ = kNever;
  std::int64_t last_bytes_ns_ = kNever;
  Eigen::Vector3d w_S_ = Eigen::Vector3d::Zero();
  std::int64_t stamp_ns_ = kNever;
  std::uint32_t new_samples_ = 0;
};

}  // namespace gazestab::loop
