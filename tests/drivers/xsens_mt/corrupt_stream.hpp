// A known MTData sequence (calibrated + sample counter, counters wrapping through 65535) with
// some frames damaged: bit flips, truncation, dropped frames, garbage full of stray preambles.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "test_helpers.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"

namespace gazestab::xsens::test {

inline const MtDataLayout CALIB_COUNTER = mtdata_layout(OUTPUTMODE_CALIB, OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT);

inline MtSample sample_for(std::uint16_t counter) {
  MtSample sample;
  sample.acc = {0.0F, 0.0F, 9.81F};
  sample.gyr = {0.001F * counter, -0.5F, 1.0F / (1.0F + counter)};
  sample.mag = {0.3F, 0.1F, -0.8F};
  sample.counter = counter;
  return sample;
}

inline std::vector<std::uint8_t> mtdata_frame(std::uint16_t counter) {
  std::array<std::uint8_t, 64> payload{};
  const std::size_t length = encode_mtdata(sample_for(counter), CALIB_COUNTER, payload);
  std::vector<std::uint8_t> frame(frame_size(length));
  build_frame(Mid::MTData, std::span(payload).first(length), frame);
  return frame;
}

inline void append(std::vector<std::uint8_t>& stream, std::span<const std::uint8_t> bytes) {
  stream.insert(stream.end(), bytes.begin(), bytes.end());
}

enum class Damage { none, bit_flip, truncate, drop, garbage_before };

struct Corrupted {
  std::vector<std::uint8_t> stream;
  std::vector<std::uint16_t> intact;
};

// A sequence of MTData frames (counters wrapping through 65535) with some of them damaged.
inline Corrupted corrupted_stream(std::mt19937& rng, std::size_t frames) {
  std::discrete_distribution<int> damage({60, 12, 10, 6, 12});
  std::uniform_int_distribution<int> byte(0, 255);
  Corrupted out;
  for (std::size_t i = 0; i < frames; ++i) {
    const auto counter = static_cast<std::uint16_t>(65400 + i);
    auto frame = mtdata_frame(counter);
    switch (static_cast<Damage>(damage(rng))) {
      case Damage::none: out.intact.push_back(counter); break;
      case Damage::bit_flip: {
        const std::size_t at = std::uniform_int_distribution<std::size_t>(0, frame.size() - 1)(rng);
        frame[at] ^= static_cast<std::uint8_t>(1U << (byte(rng) % 8));
        break;
      }
      case Damage::truncate:  // cut the counter too: bytes that happen to follow a frame
                              // missing only its checksum can legitimately complete it
        frame.resize(std::uniform_int_distribution<std::size_t>(1, frame.size() - 4)(rng));
        break;
      case Damage::drop: frame.clear(); break;
      case Damage::garbage_before: {
        std::vector<std::uint8_t> garbage(static_cast<std::size_t>(byte(rng) % 60));
        for (auto& b : garbage) b = byte(rng) < 40 ? PREAMBLE : static_cast<std::uint8_t>(byte(rng));
        if (byte(rng) < 128) append(garbage, hex("FA FF 32 26 00 00"));  // fake header
        append(out.stream, garbage);
        out.intact.push_back(counter);
        break;
      }
    }
    append(out.stream, frame);
  }
  return out;
}

}  // namespace gazestab::xsens::test
