// The controller's view of the robot: a CAN bus and an IMU byte stream. The controller never
// knows which transport fed it: SocketCAN + a termios port on the robot, the in-process
// simulated head in sim mode and in lockstep tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "can/can_frame.hpp"

namespace gazestab::loop {

/// What one can_receive_batch() call returned: `count` frames, then why it stopped: ok (the
/// span was filled; more may be queued), nothing (the bus was drained), error (a receive
/// failed after those frames).
struct CanBatch {
  std::size_t count = 0;
  hal::IoResult end = hal::IoResult::nothing;
};

/// A batch from a transport that receives one frame at a time (`one(frame)` -> IoResult, as
/// Transport::can_receive): called until it returns anything but ok or `out` is full.
template <class ReceiveOne>
CanBatch receive_each(std::span<hal::CanFrame> out, ReceiveOne&& one) noexcept {
  CanBatch batch{0, hal::IoResult::ok};
  while (batch.count < out.size()) {
    batch.end = one(out[batch.count]);
    if (batch.end != hal::IoResult::ok) break;
    ++batch.count;
  }
  return batch;
}

class Transport {
 public:
  virtual ~Transport() = default;
  /// Real-time safe, non-blocking.
  virtual hal::IoResult can_send(const hal::CanFrame& frame) noexcept = 0;
  /// Real-time safe, non-blocking: the queued frames in arrival order, at most out.size(), in
  /// one call (the loop drains the bus with one a cycle). Each frame's rx_time_ns is when it
  /// arrived, on the loop's clock (CLOCK_MONOTONIC, or simulated time).
  virtual CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept = 0;
  /// One frame (a batch of one): ok with a frame, nothing when drained, or error.
  hal::IoResult can_receive(hal::CanFrame& frame) noexcept {
    const CanBatch batch = can_receive_batch(std::span(&frame, 1));
    return batch.count == 1 ? hal::IoResult::ok : batch.end;
  }
  virtual const hal::CanBusStatus& can_status() const noexcept = 0;
  /// Real-time safe, non-blocking: bytes read into `out` (0 when none), or -1 on a port error.
  /// `rx_time_ns` is set to when those bytes had arrived, on the loop's clock (a serial port
  /// stamps no byte: the hardware gives the time the read returned).
  virtual std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept = 0;
  /// Non-blocking write of a configuration message to the IMU; false on a port error.
  virtual bool imu_write(std::span<const std::uint8_t> bytes) noexcept = 0;
  /// Whether the IMU port is open now, and how often it has been opened (a change: a device
  /// (re)connected, to be configured again). Real-time safe. Simulated IMUs are always there.
  struct ImuLink {
    bool open = true;
    std::uint32_t opens = 1;
  };
  virtual ImuLink imu_link() const noexcept { return {}; }
  /// Opens or re-opens a closed or lost IMU port. Not real-time: called from an ordinary thread
  /// (the daemon's supervisor), never from the control thread.
  virtual void service() {}
  /// Simulated transports advance their physics to `t_ns`; hardware ignores it.
  virtual void advance_to(std::int64_t /*t_ns*/) noexcept {}
};

}  // namespace gazestab::loop
