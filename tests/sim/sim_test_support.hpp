// Shared helpers of the simulated-head tests.
#pragma once

#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "config/robot_loader.hpp"
#include "sim/sim_head.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_parser.hpp"

namespace gazestab::sim::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;

inline const RobotDescription& robot_v2() {
  static const RobotDescription r =
      load_robot_description(std::string(GAZESTAB_SOURCE_DIR) + "/config/robots/icub-v2.toml");
  return r;
}

inline SimParams ideal_params() {
  SimParams p;
  p.ideal = true;
  return p;
}

/// Drains every MT byte available now into `bytes`.
inline void drain_imu(SimHead& sim, std::vector<std::uint8_t>& bytes) {
  std::array<std::uint8_t, 256> buf{};
  for (;;) {
    const std::size_t n = sim.imu_read(buf);
    bytes.insert(bytes.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    if (n < buf.size()) return;
  }
}

/// Parses a byte stream with the daemon's parser and decoder; returns the samples.
inline std::vector<xsens::MtSample> parse_samples(const std::vector<std::uint8_t>& bytes,
                                                  const SimParams& p,
                                                  xsens::MtParserStats* parser_stats = nullptr,
                                                  xsens::MtDataStats* data_stats = nullptr) {
  xsens::MtParser parser;
  xsens::MtDataDecoder decoder(xsens::mtdata_layout(p.mt_output_mode, p.mt_output_settings));
  std::vector<xsens::MtSample> out;
  std::size_t at = 0;
  while (at < bytes.size()) {
    const std::size_t len = std::min<std::size_t>(512, bytes.size() - at);
    at += parser.feed(std::span<const std::uint8_t>(bytes.data() + at, len));
    xsens::MtMessage m;
    while (parser.next(m)) {
      xsens::MtSample s;
      if (decoder.decode(m, s) == xsens::MtDataDecoder::Result::sample) out.push_back(s);
    }
  }
  if (parser_stats != nullptr) *parser_stats = parser.stats();
  if (data_stats != nullptr) *data_stats = decoder.stats();
  return out;
}

/// Drains the CAN receive queue.
inline std::vector<hal::CanFrame> drain_can(SimHead& sim) {
  std::vector<hal::CanFrame> out;
  hal::CanFrame f;
  while (sim.can_receive(f)) out.push_back(f);
  return out;
}

}  // namespace gazestab::sim::test
