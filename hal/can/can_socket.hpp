// SocketCAN raw socket: non-blocking send/receive of classic CAN frames on one interface.
// Thin OS access only; no iCub protocol knowledge. Interface contract shared by the daemon,
// the board mock (tools/boards) and the vcan tests.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "can/can_frame.hpp"

namespace gazestab::hal {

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

  /// Opens a raw socket bound to `iface` (e.g. "vcan0", "can0"), non-blocking, with error
  /// frames and drop counting enabled; frames are stamped with the CLOCK_MONOTONIC read time.
  /// On failure returns false and error() names the interface and the errno text. Not
  /// real-time safe.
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
