// The MTx's serial port as the control loop uses it: opened, and re-opened after an unplug, by
// service() in an ordinary thread (the daemon's supervisor); read and written by the control
// thread only while it owns the port. Ownership passes through one atomic: the supervisor hands
// an open port over, the control thread hands a lost one back; neither ever waits, and the
// control thread makes no open() or close() call.
#pragma once

#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <utility>

#include "loop/transport.hpp"
#include "serial/serial_port.hpp"

namespace gazestab::app {

class ImuPort {
 public:
  /// `path` empty: no IMU (never opened). Opens nothing yet.
  ImuPort(std::string path, const hal::SerialConfig& config) : path_(std::move(path)), config_(config) {}
  ImuPort(const ImuPort&) = delete;
  ImuPort& operator=(const ImuPort&) = delete;

  /// Control thread. Bytes read (0 while not open), -1 on a port error; an unplugged device
  /// hands the port back to service(). `rx_time_ns` = when read() returned (CLOCK_MONOTONIC).
  std::ptrdiff_t read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept;
  /// Control thread. False while not open or on a port error.
  bool write(std::span<const std::uint8_t> bytes) noexcept;
  /// Any thread, real-time safe.
  loop::Transport::ImuLink link() const noexcept;
  /// Ordinary thread only: opens the port if it is closed or was lost; each new failure reason
  /// is said once on stderr ("gazestab: IMU: <reason>; retried in the background").
  void service();
  /// The latest open failure (service()'s thread only).
  const std::string& last_error() const { return last_error_; }

 private:
  enum Owner : int { kClosed, kOpen, kLost };
  bool loop_owns() const noexcept { return owner_.load(std::memory_order_acquire) == kOpen; }
  void hand_back_if_lost() noexcept;

  std::string path_;
  hal::SerialConfig config_;
  hal::SerialPort port_;
  std::atomic<int> owner_{kClosed};
  std::atomic<std::uint32_t> opens_{0};
  std::string last_error_;
};

}  // namespace gazestab::app
