#include "loop/bus_load.hpp"

namespace gazestab::loop {

BusLoad bus_load(const RobotDescription& robot, double command_rate_hz, int num_commanded_joints) {
  BusLoad load;
  load.command_bits_per_s = num_commanded_joints * command_rate_hz * can_frame_bits(5);
  for (int i = 0; i < robot.num_boards; ++i) {
    const auto& board = robot.boards[static_cast<std::size_t>(i)];
    load.broadcast_bits_per_s += 1000.0 / board.position_period_ms * can_frame_bits(8);
  }
  load.fraction =
      (load.command_bits_per_s + load.broadcast_bits_per_s) / static_cast<double>(robot.can_bitrate);
  return load;
}

}  // namespace gazestab::loop
