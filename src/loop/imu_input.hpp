// The IMU byte stream turned into gyro samples: the Xsens parser and MTData decoder, drained
// each cycle. Pure and real-time safe; fed by whatever transport carries the bytes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "loop/stamp.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::loop {

class ImuInput {
 public:
  explicit ImuInput(const xsens::MtDataLayout& layout) : decoder_(layout) {}

  /// Feeds received bytes that arrived at `rx_ns`; keeps the newest gyro sample, stamped with
  /// the arrival of the chunk that completed it. Messages that are not
  /// MTData (acks while configuring) are handed to `on_other` (a callable taking MtMessage).
  template <typename OnOther>
  void feed(std::span<const std::uint8_t> bytes, std::int64_t rx_ns, OnOther&& on_other) noexcept {
    parser_.feed(bytes);
    xsens::MtMessage message;
    xsens::MtSample sample;
    while (parser_.next(message)) {
      if (decoder_.decode(message, sample) == xsens::MtDataDecoder::Result::sample) {
        w_S_ = Eigen::Vector3f(sample.gyr[0], sample.gyr[1], sample.gyr[2]).cast<double>();
        stamp_ns_ = rx_ns;
        ++new_samples_;
      } else {
        on_other(message);
      }
    }
  }

  /// Number of samples since the last call (and resets it).
  std::uint32_t take_new_samples() noexcept {
    const auto n = new_samples_;
    new_samples_ = 0;
    return n;
  }
  const Eigen::Vector3d& w_S() const noexcept { return w_S_; }
  std::int64_t stamp_ns() const noexcept { return stamp_ns_; }
  bool fresh(std::int64_t now_ns, std::int64_t timeout_ns) const noexcept {
    return now_ns - stamp_ns_ <= timeout_ns;
  }
  const xsens::MtParserStats& parser_stats() const noexcept { return parser_.stats(); }
  const xsens::MtDataStats& data_stats() const noexcept { return decoder_.stats(); }

 private:
  xsens::MtParser parser_{xsens::MAXSHORTDATALEN};
  xsens::MtDataDecoder decoder_;
  Eigen::Vector3d w_S_ = Eigen::Vector3d::Zero();
  std::int64_t stamp_ns_ = kNever;
  std::uint32_t new_samples_ = 0;
};

}  // namespace gazestab::loop
