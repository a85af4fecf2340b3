// Where a joint lives on the iCub CAN bus and how its encoder reads: the per-joint layout the
// codec's unit conversions take (a robot description fills one per joint).
#pragma once

#include <cstdint>

namespace gazestab::icub_can {

/// Where a joint lives on the CAN bus and how its encoder reads.
struct JointCan {
  std::uint8_t address = 0;      ///< board CAN address, 1..14
  std::uint8_t axis = 0;         ///< axis bit within the address, 0 or 1
  double encoder = 1.0;          ///< ticks per joint degree, sign included
  double zero_deg = 0.0;         ///< deg = ticks / encoder - zero_deg
  std::uint8_t vel_shift = 8;    ///< VELOCITY_MOVE unit is 2^-vel_shift ticks/ms
};

}  // namespace gazestab::icub_can
