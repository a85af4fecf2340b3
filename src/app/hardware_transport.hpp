// The robot: SocketCAN for the motor boards, a termios port for the Xsens MTx (imu_port.hpp:
// opened and re-opened by service() in an ordinary thread, never by the control thread).
#pragma once

#include <span>
#include <string>

#include "app/imu_port.hpp"
#include "app/settings.hpp"
#include "can/can_socket.hpp"
#include "loop/transport.hpp"

namespace gazestab::app {

class HardwareTransport final : public loop::Transport {
 public:
  /// Opens the CAN socket, with receive filters for the robot's boards (throws
  /// std::runtime_error naming the device and the reason), and tries the IMU port once (a
  /// missing one is said on stderr and retried by service()). Not real-time safe.
  explicit HardwareTransport(const Settings& settings);

  hal::IoResult can_send(const hal::CanFrame& frame) noexcept override { return can_.send(frame); }
  /// recvmmsg into `out` (at most CanSocket::kMaxBatch frames a call) until it is full or a
  /// read returns no frame; a failed read ends the batch with error.
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override;
  const hal::CanBusStatus& can_status() const noexcept override { return can_.status(); }
  /// Stamps the bytes with the time read() returned (CLOCK_MONOTONIC): a tty keeps no
  /// per-byte time, and the loop drains the port every cycle. 0 while the port is not open; an
  /// unplugged device (-1) hands the port back to service().
  std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept override {
    return imu_.read(out, rx_time_ns);
  }
  bool imu_write(std::span<const std::uint8_t> bytes) noexcept override { return imu_.write(bytes); }
  ImuLink imu_link() const noexcept override { return imu_.link(); }
  /// Opens the IMU port if it is closed or was lost; each new failure reason said once on stderr.
  void service() override { imu_.service(); }

 private:
  hal::CanSocket can_;
  ImuPort imu_;
};

}  // namespace gazestab::app
