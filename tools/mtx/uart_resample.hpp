// What a UART receiver set to another baud rate than the sender's reads: the sender's bytes as
// a line signal (idle high; start bit 0, 8 data bits LSB first, stop bits 1; bytes back to
// back), sampled the way a UART does at its own rate: it waits for a falling edge, samples the
// start bit in its middle (a high there is a glitch: it hunts again), then the data bits and the
// stop bit at its own bit period. A low stop bit is a framing error, which a Linux tty without
// IGNPAR/PARMRK delivers as a 0x00 byte. Used by gazestab-mtx --baud-mismatch (and its tests).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace gazestab::tools {

struct UartLink {
  std::uint32_t sender_baud = 115200;
  std::uint32_t receiver_baud = 115200;
  unsigned stop_bits = 1;  ///< the sender's
};

/// The bytes the receiver reads while the sender sends `bytes` (then the line stays idle).
std::vector<std::uint8_t> uart_resample(std::span<const std::uint8_t> bytes, const UartLink& link);

}  // namespace gazestab::tools
