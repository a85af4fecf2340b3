// The CAN frame, the bus status and the result of a non-blocking call: the types every layer
// above the socket shares (protocol codecs, the controller, the simulated head, the tools),
// without the socket or <linux/can.h>.
#pragma once

#include <array>
#include <cstdint>

namespace gazestab::hal {

/// A classic CAN frame as the protocol layers see it (no <linux/can.h> in their headers).
struct CanFrame {
  std::uint32_t id = 0;             ///< 11-bit standard identifier
  std::uint8_t dlc = 0;             ///< 0..8
  std::array<std::uint8_t, 8> data{};
  /// When the frame arrived, CLOCK_MONOTONIC ns: the time the socket read returned it
  /// (can_socket.cpp says why not the kernel's CLOCK_REALTIME stamp); simulated time in the sim;
  /// a wall-clock time when parsed from a candump log (tools/common). 0 on send.
  std::int64_t rx_time_ns = 0;
};

/// Bus state seen through CAN error frames (CAN_ERR_FLAG).
struct CanBusStatus {
  bool bus_off = false;
  bool error_passive = false;
  bool controller_problem = false;  ///< CAN_ERR_CRTL: rx/tx overflow or warning
  std::uint32_t error_frames = 0;   ///< every error frame received
  std::uint32_t tx_queue_full = 0;  ///< sends refused with ENOBUFS/EAGAIN (counted, not fatal)
  std::uint32_t rx_dropped = 0;     ///< SO_RXQ_OVFL: frames the kernel dropped for this socket
                                    ///< (running total, as stamped on the latest frame read:
                                    ///< drops show with the first frame queued after them)
  // Added with the implementation (one counter per failure kind):
  std::uint32_t send_errors = 0;    ///< sends failing otherwise (ENETDOWN, EBADF, short write, ...)
  std::uint32_t invalid_frames = 0; ///< send() refused: id > 0x7FF or dlc > 8 (nothing sent)
  std::uint32_t receive_errors = 0; ///< recvmsg failing with anything but EAGAIN
  std::uint32_t rx_ignored = 0;     ///< received but not representable: extended id, RTR, short read
  std::uint32_t last_error_class = 0;  ///< CAN_ERR_MASK bits of the latest error frame
};

/// Three-way result of a non-blocking call, as in ArduPilot's CANIface.
enum class IoResult : std::int8_t { error = -1, nothing = 0, ok = 1 };

}  // namespace gazestab::hal
