#include "app/hardware_transport.hpp"

#include <stdexcept>
#include <vector>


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

hal::SerialConfig serial_config(const SerialSettings& port) {
  hal::SerialConfig serial;
  serial.baud = static_cast<std::uint32_t>(port.baud);
  serial.stop_bits = static_cast<unsigned>(port.stop_bits);
  return serial;
}

}  // namespace

HardwareTransport::HardwareTransport(const Settings& settings)
    : imu_(settings.imu_port.port, serial_config(settings.imu_port)) {
  if (!can_.open(settings.can_iface) || !can_.set_filters(board_filters(settings.robot))) {
    throw std::runtime_error(can_.error());
  }
  service();
}

loop::CanBatch HardwareTransport::can_receive_batch(std::span<hal::CanFrame> out) noexcept {
  loop::CanBatch batch;
  while (batch.count < out.size()) {
    const auto errors = can_.status().receive_errors;
    const std::size_t got = can_.receive_many(out.subspan(batch.count));
    batch.count += got;
    if (can_.status().receive_errors != errors) {
      batch.end = hal::IoResult::error;
      return batch;
    }
    if (got == 0) return batch;
  }
  batch.end = hal::IoResult::ok;
  return batch;
}

}  // namespace gazestab::app
