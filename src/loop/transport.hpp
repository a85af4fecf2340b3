// The controller's view of the robot: a CAN bus and an IMU byte stream. The controller never
// knows which transport fed it: SocketCAN + a termios port on the robot, the in-process
// simulated head in sim mode and in lockstep tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "can/can_frame.hpp"

namespace gazestab::loop {

class Transport {
 public:
  virtual ~Transport() = default;
  /// Real-time safe, non-blocking.
  virtual hal::IoResult can_send(const hal::CanFrame& frame) noexcept = 0;
  /// Real-time safe, non-blocking: ok with a frame, nothing when drained. The frame's
  /// rx_time_ns is when it arrived, on the loop's clock (CLOCK_MONOTONIC, or simulated time).
  virtual hal::IoResult can_receive(hal::CanFrame& frame) noexcept = 0;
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
