// A joint angle a person typed, checked against the robot description's position limits.
#pragma once

#include <string_view>

#include "robot/robot_description.hpp"

namespace gazestab::tools {

/// Refuses (InputError naming `option` and the joint's limits) an angle of `joint` that is not
/// finite or outside [min_deg, max_deg] of the robot description.
void check_joint_angle(const RobotDescription& robot, Joint joint, double deg, std::string_view option);

}  // namespace gazestab::tools
