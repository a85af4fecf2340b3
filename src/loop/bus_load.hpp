// CAN bus load that a configuration implies, computed once at start.
#pragma once

#include "robot/robot_description.hpp"

namespace gazestab::loop {

/// Bits on the wire of one classic CAN frame with an 11-bit ID and `dlc` data bytes, worst-case
/// bit stuffing included: 34 + 8 dlc stuffable bits (SOF to CRC) get one stuff bit per 4, then
/// 13 fixed bits (CRC delimiter, ACK, EOF, intermission).
constexpr int can_frame_bits(int dlc) {
  const int stuffable = 34 + 8 * dlc;
  return stuffable + (stuffable - 1) / 4 + 13;
}
static_assert(can_frame_bits(8) == 135 && can_frame_bits(5) == 105 && can_frame_bits(0) == 55);

struct BusLoad {
  double command_bits_per_s = 0.0;    ///< our VELOCITY_MOVE stream to the head boards
  double broadcast_bits_per_s = 0.0;  ///< the boards' POSITION broadcasts
  double fraction = 0.0;              ///< of the robot's bitrate
};

/// Our `num_commanded_joints` VELOCITY_MOVE frames (DLC 5) at `command_rate_hz` plus every
/// board's POSITION broadcast (DLC 8) at its period. STATUS (on change, 5 s) is negligible.
BusLoad bus_load(const RobotDescription& robot, double command_rate_hz, int num_commanded_joints);

}  // namespace gazestab::loop
