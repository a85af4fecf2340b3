#include "app/imu_port.hpp"

#include "common/message.hpp"
#include "os/clock.hpp"

namespace gazestab::app {

void ImuPort::service() {
  if (path_.empty() || loop_owns()) return;
  port_.close();
  if (!port_.open(path_, config_)) {
    if (port_.error() != last_error_) {
      last_error_ = port_.error();
      say_to_stderr(Priority::warning, "gazestab: IMU: {}; retried in the background", last_error_);
    }
    return;
  }
  last_error_.clear();
  owner_.store(kOpen, std::memory_order_release);  // publishes the open port
  opens_.fetch_add(1, std::memory_order_release);  // a new count implies the port is visible
}

loop::Transport::ImuLink ImuPort::link() const noexcept {
  const auto opens = opens_.load(std::memory_order_acquire);  // before the owner: see service()
  return {loop_owns(), opens};
}

void ImuPort::hand_back_if_lost() noexcept {
  if (port_.disconnected()) owner_.store(kLost, std::memory_order_release);
}

std::ptrdiff_t ImuPort::read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept {
  if (!loop_owns()) return 0;
  const auto result = port_.read(out);
  rx_time_ns = hal::monotonic_ns();
  if (result.error()) {
    hand_back_if_lost();
    return -1;
  }
  return static_cast<std::ptrdiff_t>(result.bytes);
}

bool ImuPort::write(std::span<const std::uint8_t> bytes) noexcept {
  if (!loop_owns()) return false;
  if (!port_.write(bytes).error()) return true;
  hand_back_if_lost();
  return false;
}

}  // namespace gazestab::app
