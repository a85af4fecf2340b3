// Loads config/robots/*.toml into the robot data model (src/robot/robot_description.hpp).
#pragma once

#include <filesystem>

#include "robot/robot_description.hpp"

namespace gazestab {

/// Reads and validates a robot description. Throws ConfigError (config/config_error.hpp)
/// naming file, key and reason for a missing, misspelled, unknown or out-of-range key.
/// Not real-time safe (start-up only).
RobotDescription load_robot_description(const std::filesystem::path& file);

}  // namespace gazestab
