// MTData (MID 0x32) payload layout, decoding and encoding, driven by the configured OutputMode
// and OutputSettings ([UM] p-32..34). Pure and real-time safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_protocol.hpp"

namespace gazestab::xsens {

enum class Orientation : std::uint8_t { none, quaternion, euler, matrix };

/// Which outputs an MTData payload carries, in [UM] p-34 order: temperature, calibrated
/// acc/gyr/mag, orientation, auxiliary AIN1/AIN2, sample counter (always last).
struct MtDataLayout {
  bool supported = false;  ///< false: a mode/format this driver does not decode (raw, MTi-G)
  bool fixed_point = false;  ///< signed 12.20 instead of IEEE float
  bool temp = false;
  bool acc = false;
  bool gyr = false;
  bool mag = false;
  Orientation orientation = Orientation::none;
  bool ain1 = false;
  bool ain2 = false;
  bool counter = false;
  std::size_t length = 0;  ///< expected payload bytes
};

/// The layout for SetOutputMode `mode` and SetOutputSettings `settings`.
MtDataLayout mtdata_layout(std::uint16_t mode, std::uint32_t settings);

/// Values of one MTData message; only the fields the layout enables are meaningful.
struct MtSample {
  float temp = 0.0F;                ///< degC
  std::array<float, 3> acc{};       ///< m/s^2, sensor frame S, gravity included
  std::array<float, 3> gyr{};       ///< rad/s, sensor frame S
  std::array<float, 3> mag{};       ///< a.u., normalised to the earth field
  std::array<float, 4> quat{};      ///< q0 (real) q1 q2 q3
  std::array<float, 3> euler{};     ///< roll pitch yaw, degrees
  std::array<float, 9> matrix{};    ///< a..i
  std::array<std::uint16_t, 2> ain{};
  std::uint16_t counter = 0;
};

/// Decodes `data` (an MTData payload); false when its length differs from layout.length.
bool decode_mtdata(std::span<const std::uint8_t> data, const MtDataLayout& layout,
                   MtSample& sample);
/// Encodes `sample` as an MTData payload into `out`; returns the bytes written, 0 if too small.
std::size_t encode_mtdata(const MtSample& sample, const MtDataLayout& layout,
                          std::span<std::uint8_t> out);

/// The code of an Error (0x42) message; nullopt for any other message or a malformed one.
std::optional<std::uint8_t> error_code_of(const MtMessage& message);

/// A counter per failure kind of the measurement stream.
struct MtDataStats {
  std::uint64_t samples = 0;          ///< MTData decoded
  std::uint64_t length_mismatch = 0;  ///< MTData whose length differs from the configured layout
  std::uint64_t counter_gaps = 0;     ///< discontinuities of the 16-bit sample counter
  std::uint64_t lost_samples = 0;     ///< samples missing according to the counter
  std::uint64_t device_errors = 0;    ///< Error (0x42) messages
  std::uint64_t other_messages = 0;   ///< anything else (acks during measurement, ...)
  std::uint8_t last_error_code = 0;
};

/// Turns received messages into samples for one configured layout, tracking counter gaps.
class MtDataDecoder {
 public:
  enum class Result : std::uint8_t { sample, device_error, bad_length, other };

  explicit MtDataDecoder(const MtDataLayout& layout) : layout_(layout) {}
  /// Real-time safe. `sample` is written only when the result is Result::sample.
  Result decode(const MtMessage& message, MtSample& sample);
  const MtDataLayout& layout() const { return layout_; }
  const MtDataStats& stats() const { return stats_; }

 private:
  void track_counter(std::uint16_t counter);

  MtDataLayout layout_;
  MtDataStats stats_{};
  bool have_counter_ = false;
  std::uint16_t last_counter_ = 0;
};

}  // namespace gazestab::xsens
