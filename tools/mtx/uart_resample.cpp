#include "uart_resample.hpp"

namespace gazestab::tools {
namespace {

/// The line level at time t (in sender bit periods from the first start bit).
class LineSignal {
 public:
  LineSignal(std::span<const std::uint8_t> bytes, unsigned stop_bits)
      : bytes_(bytes), frame_bits_(10 + (stop_bits > 1 ? 1 : 0)) {}

  bool level(double t) const {
    if (t < 0.0) return true;
    const auto bit = static_cast<std::size_t>(t);
    const std::size_t byte = bit / frame_bits_;
    if (byte >= bytes_.size()) return true;  // idle after the last byte
    const std::size_t in_frame = bit % frame_bits_;
    if (in_frame == 0) return false;         // start bit
    if (in_frame <= 8) return ((bytes_[byte] >> (in_frame - 1)) & 1U) != 0;
    return true;                             // stop bits
  }
  double end() const { return static_cast<double>(bytes_.size() * frame_bits_); }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t frame_bits_;
};

}  // namespace

std::vector<std::uint8_t> uart_resample(std::span<const std::uint8_t> bytes, const UartLink& link) {
  const LineSignal line(bytes, link.stop_bits);
  // The receiver's bit period in sender bit periods; it hunts for an edge at 16x oversampling.
  const double bit = static_cast<double>(link.sender_baud) / link.receiver_baud;
  const double tick = bit / 16.0;
  std::vector<std::uint8_t> out;
  for (double t = 0.0; t < line.end(); t += tick) {
    if (line.level(t)) continue;                      // wait for the start bit's edge
    if (line.level(t + bit / 2)) continue;            // a glitch, not a start bit
    std::uint8_t value = 0;
    for (int i = 0; i < 8; ++i) {
      if (line.level(t + bit * (1.5 + i))) value = static_cast<std::uint8_t>(value | (1U << i));
    }
    const bool stop = line.level(t + bit * 9.5);
    out.push_back(stop ? value : 0x00);               // framing error: read as NUL
    t += bit * 9.5;                                   // hunt again from the middle of the stop bit
  }
  return out;
}

}  // namespace gazestab::tools
