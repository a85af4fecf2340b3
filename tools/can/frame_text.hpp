// Human-readable one-line descriptions of iCub motor-control CAN frames (gazestab-can decode).
// Not real-time safe (allocates).
#pragma once

#include <string>

#include "candump_format.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"

namespace gazestab::tools {

/// e.g. "POSITION neck_pitch=1.234 neck_roll=-0.500",
///      "VELOCITY_MOVE eyes_version 10.000 deg/s acc 1", "SET_CONTROL_MODE eyes_version velocity",
///      "STATUS eyes_version=velocity eyes_vergence=idle", "REPLY GET_FIRMWARE_VERSION ...".
/// Frames of other classes or types are described by their ID fields and raw bytes.
std::string describe_frame(const hal::CanFrame& f, const JointMap& map);

/// Any frame a candump log can hold: 11-bit data frames as describe_frame(); the others in
/// candump's notation after a label, e.g. "EXTENDED 1F334455#1122", "REMOTE_REQUEST 123#R3",
/// "ERRORFRAME 20000044#0004000000000000 controller-problem{rx-error-passive},bus-off"
/// (the class and controller-problem names of can-utils' candump -e).
std::string describe_frame(const TextFrame& f, const JointMap& map);

}  // namespace gazestab::tools
