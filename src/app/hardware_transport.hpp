// The robot: SocketCAN for the motor boards, a termios port for the Xsens MTx.
#pragma once

#include <array>
#include <string>

#include "app/settings.hpp"
#include "can/can_socket.hpp"
#include "loop/transport.hpp"
#include "serial/serial_port.hpp"

namespace gazestab::app {

class HardwareTransport final : public loop::Transport {
 public:
  /// Opens both ports, with receive filters for the robot's boards. Throws std::runtime_error
  /// naming the device and the reason. Not real-time safe.
  explicit HardwareTransport(const Settings& settings);

  hal::IoResult can_send(const hal::CanFrame& frame) noexcept override { return can_.send(frame); }
  /// Serves frames from a batch read with one recvmmsg, refilled when empty.
  hal::IoResult can_receive(hal::CanFrame& frame) noexcept override;
  const hal::CanBusStatus& can_status() const noexcept override { return can_.status(); }
  /// Stamps the bytes with the time read() returned (CLOCK_MONOTONIC): a tty keeps no
  /// per-byte time, and the loop drains the port every cycle.
  std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept override;
  bool imu_write(std::span<const std::uint8_t> bytes) noexcept override;

 private:
  hal::CanSocket can_;
  std::array<hal::CanFrame, hal::CanSocket::kMaxBatch> rx_{};
  std::size_t rx_next_ = 0;
  std::size_t rx_count_ = 0;
  hal::SerialPort imu_;
  std::int64_t next_reopen_ns_ = 0;
};

}  // namespace gazestab::app
