// Shared helpers of the kinematics tests: the two robot descriptions and random in-limit poses.
#pragma once

#include <array>
#include <numbers>
#include <random>
#include <string>

#include "config/robot_loader.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::kin::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;
inline constexpr std::array<const char*, 2> kRobotNames = {"icub-v1", "icub-v2"};

inline std::string robot_path(const std::string& name) {
  return std::string(GAZESTAB_SOURCE_DIR) + "/config/robots/" + name + ".toml";
}

inline const RobotDescription& robot(const std::string& name) {
  static const RobotDescription v1 = load_robot_description(robot_path("icub-v1"));
  static const RobotDescription v2 = load_robot_description(robot_path("icub-v2"));
  return name == "icub-v1" ? v1 : v2;
}

/// Joint vector from degrees, robot-part order.
inline JointVector q_deg(double ty, double tr, double tp, double np, double nr, double ny,
                         double tilt, double version, double vergence) {
  JointVector q;
  q << ty, tr, tp, np, nr, ny, tilt, version, vergence;
  return q * kDeg;
}

/// A uniformly random pose inside the robot's position limits; vergence at least
/// min_vergence_deg (the original stabilizer clamps it to >= 1 deg).
inline JointVector random_pose(const RobotDescription& r, std::mt19937_64& rng,
                               double min_vergence_deg = 1.0) {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) {
    const JointSpec& s = r.joints[static_cast<std::size_t>(j)];
    double lo = s.min_deg;
    if (j == index(Joint::eyes_vergence) && lo < min_vergence_deg) lo = min_vergence_deg;
    q(j) = std::uniform_real_distribution<double>(lo, s.max_deg)(rng) * kDeg;
  }
  return q;
}

}  // namespace gazestab::kin::test
