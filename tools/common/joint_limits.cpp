#include "joint_limits.hpp"

#include <fmt/format.h>

#include <cmath>

#include "common/input_error.hpp"

namespace gazestab::tools {

void check_joint_angle(const RobotDescription& robot, Joint joint, double deg, std::string_view option) {
  const JointSpec& spec = robot.joint(joint);
  if (!std::isfinite(deg) || deg < spec.min_deg || deg > spec.max_deg) {
    throw InputError(fmt::format("{}: {} = {} deg is outside its limits [{}, {}] deg (robot {})", option,
                                 name(joint), deg, spec.min_deg, spec.max_deg, robot.name.data()));
  }
}

}  // namespace gazestab::tools
