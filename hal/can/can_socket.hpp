// SocketCAN raw socket: non-blocking send/receive of classic CAN frames on one interface.
// Thin OS access only; no iCub protocol knowledge. Interface contract shared by the daemon,
// the board mock (tools/boards) and the vcan tests.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace gazestab::hal {

/// A classic CAN frame as the protocol layers see it (no <linux/can.h> in their headers).
struct CanFrame {
  std::uint32_t id = 0;             ///< 11-bit standard identifier
  std::uint8_t dlc = 0;             ///< 0..8
  std::array<std::uint8_t, 8> data{};
  std::int64_t rx_time_ns = 0;      ///< kernel receive timestamp, CLOCK_REALTIME ns (0 on send)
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

/// Receive filter: accept frames with (id & mask) == (want & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

class CanSocket {
 public:
  CanSocket() = default;
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;
  CanSocket(CanSocket&& other) noexcept;
  CanSocket& operator=(CanSocket&& other) noexcept;
  ~CanSocket();

  /// Opens a raw socket bound to `iface` (e.g. "vcan0", "can0"), non-blocking, with kernel
  /// timestamps, error frames and drop counting enabled. On failure returns false and
  /// error() names the interface and the errno text. Not real-time safe.
  bool open(std::string_view iface);
  /// Replaces the receive filters (an empty span accepts every frame). Not real-time safe.
  bool set_filters(std::span<const CanFilter> filters);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }

  /// Real-time safe: one send, never blocks. nothing = TX queue full (counted).
  IoResult send(const CanFrame& frame);
  /// Real-time safe: one receive, never blocks. Error frames update status() and return
  /// nothing; data frames return ok. (An error frame is consumed and the next queued frame
  /// read in the same call, at most 8 error frames per call, so a drain loop
  /// `while (receive(f) == IoResult::ok)` is not cut short by one error frame.)
  IoResult receive(CanFrame& frame);
  /// Real-time safe, never blocks: up to min(out.size(), kMaxBatch) queued frames with one
  /// recvmmsg (one system call per cycle instead of one per frame). Error frames update
  /// status() and are not returned. Returns the number of data frames written to `out`.
  std::size_t receive_many(std::span<CanFrame> out);
  static constexpr std::size_t kMaxBatch = 32;

  const CanBusStatus& status() const { return status_; }
  /// Text of the last open()/set_filters() failure, e.g. "vcan0: No such device".
  const std::string& error() const { return error_; }
  /// errno of the last failed send()/receive() (0 if none); the real-time paths do not
  /// touch error() because building a string would allocate.
  int last_errno() const { return last_errno_; }

 private:
  int fd_ = -1;
  int last_errno_ = 0;
  CanBusStatus status_{};
  std::string error_;
};

}  // namespace gazestab::hal
