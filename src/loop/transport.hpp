// The controller's view of the robot: a CAN bus and an IMU byte stream. The controller never
// knows which transport fed it: SocketCAN + a termios port on the robot, the in-process
// simulated head in sim mode and in lockstep tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "can/can_frame.hpp"

namespace gazestab::loop {

/// What one batch call did. can_receive_batch(): `count` frames, then why it stopped: ok (the
/// span was filled; more may be queued), nothing (the bus was drained), error (a receive failed
/// after those frames). can_send_batch(): the first `count` frames went out, then the next was
/// refused (nothing: TX queue full) or failed (error) and the call stopped; ok when all went out.
struct CanBatch {
  std::size_t count = 0;
  hal::IoResult end = hal::IoResult::nothing;
};

/// A batch done one frame at a time (`one(frame)` -> IoResult, as Transport::can_receive or
/// can_send): called on each frame in order until it returns anything but ok.
template <class Frame, class One>
CanBatch each_frame(std::span<Frame> frames, One&& one) noexcept {
  CanBatch batch{0, hal::IoResult::ok};
  while (batch.count < frames.size()) {
    batch.end = one(frames[batch.count]);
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
  /// The frames in order, each as can_send() would send it, up to the first one refused or
  /// failed (the caller counts it and sends the rest with another call, as sendmmsg does). One
  /// call for a cycle's VELOCITY_MOVE frames. Real-time safe, non-blocking.
  virtual CanBatch can_send_batch(std::span<const hal::CanFrame> frames) noexcept {
    return each_frame(frames, [this](const hal::CanFrame& frame) { return can_send(frame); });
  }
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
