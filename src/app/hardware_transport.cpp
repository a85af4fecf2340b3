#include "app/hardware_transport.hpp"

#include <stdexcept>
#include <vector>

#include "os/clock.hpp"

namespace gazestab::app {
namespace {

/// Frames from the robot's boards (source nibble = board address, any class) and the
/// polling commands other hosts send to the torso boards (class 0, destination = address).
std::vector<hal::CanFilter> board_filters(const RobotDescription& robot) {
  std::vector<hal::CanFilter> filters;
  for (int i = 0; i < robot.num_boards; ++i) {
    const std::uint32_t address = robot.boards[static_cast<std::size_t>(i)].address;
    filters.push_back({address << 4, 0x0F0});
    filters.push_back({address, 0x70F});
  }
  return filters;
}

}  // namespace

HardwareTransport::HardwareTransport(const Settings& settings) {
  if (!can_.open(settings.can_iface) || !can_.set_filters(board_filters(settings.robot))) {
    throw std::runtime_error(can_.error());
  }
  hal::SerialConfig serial;
  serial.baud = static_cast<std::uint32_t>(settings.imu_port.baud);
  serial.stop_bits = static_cast<unsigned>(settings.imu_port.stop_bits);
  if (!imu_.open(settings.imu_port.port, serial)) throw std::runtime_error(imu_.error());
}

hal::IoResult HardwareTransport::can_receive(hal::CanFrame& frame) noexcept {
  if (rx_next_ == rx_count_) {
    const auto errors = can_.status().receive_errors;
    rx_next_ = 0;
    rx_count_ = can_.receive_many(rx_);
    if (rx_count_ == 0) {
      return can_.status().receive_errors != errors ? hal::IoResult::error : hal::IoResult::nothing;
    }
  }
  frame = rx_[rx_next_++];
  return hal::IoResult::ok;
}

std::ptrdiff_t HardwareTransport::imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept {
  if (imu_.disconnected()) {
    // An unplugged USB converter: try to reopen once a second (a syscall, but only while the
    // IMU is already stale and iFB has fallen back).
    const auto now = hal::monotonic_ns();
    if (now < next_reopen_ns_) return -1;
    next_reopen_ns_ = now + hal::kNsPerSec;
    if (!imu_.reopen()) return -1;
  }
  const auto result = imu_.read(out);
  rx_time_ns = hal::monotonic_ns();
  if (result.error()) return -1;
  return static_cast<std::ptrdiff_t>(result.bytes);
}

bool HardwareTransport::imu_write(std::span<const std::uint8_t> bytes) noexcept {
  return !imu_.write(bytes).error();
}

}  // namespace gazestab::app
