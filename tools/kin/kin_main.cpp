// gazestab-kin: the kinematics of one pose as one JSON object, for checks and scripts.
//   gazestab-kin --robot config/robots/icub-v2.toml --torso YAW ROLL PITCH
//                --head NP NR NY TILT VERSION VERGENCE
// Angles in degrees, robot-part order; an angle outside the joint's limits (the robot
// description's min_deg..max_deg) or not finite is refused, exit 2. Output (root frame, metres,
// radians): x_fp, J_E (rows x y z, columns tilt version vergence), J_TN (rows vx vy vz wx wy wz,
// columns torso yaw roll pitch, neck pitch roll yaw), x_imu, R_imu, o_left, o_right. Exit 1 when
// the fixation point is undefined (parallel optical axes), 2 when an argument or the robot
// description is refused.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "config/robot_loader.hpp"
#include "joint_limits.hpp"
#include "kinematics/head_kinematics.hpp"

namespace {

template <typename Derived>
std::string vector_json(const Eigen::MatrixBase<Derived>& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    s += fmt::format("{}{:.17g}", i == 0 ? "" : ", ", v(i));
  }
  return s + "]";
}

template <typename Derived>
std::string matrix_json(const Eigen::MatrixBase<Derived>& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += (r == 0 ? "" : ", ") + vector_json(m.row(r).transpose());
  }
  return s + "]";
}

/// The pose's JSON, or exit 1 when it has no fixation point.
int print_pose(const gazestab::RobotDescription& robot, const std::vector<double>& torso_deg,
               const std::vector<double>& head_deg) {
  std::vector<double> q_deg = torso_deg;
  q_deg.insert(q_deg.end(), head_deg.begin(), head_deg.end());
  constexpr double kDeg = std::numbers::pi / 180.0;
  gazestab::kin::JointVector q;
  for (int j = 0; j < gazestab::kNumJoints; ++j) {
    const double deg = q_deg[static_cast<std::size_t>(j)];
    gazestab::tools::check_joint_angle(robot, static_cast<gazestab::Joint>(j), deg, j < 3 ? "--torso" : "--head");
    q(j) = deg * kDeg;
  }
  gazestab::kin::HeadKinematicsData d;
  const gazestab::kin::KinStatus status = gazestab::kin::compute(robot, q, d);
  if (status != gazestab::kin::KinStatus::ok) {
    std::fprintf(stderr,
                 "gazestab-kin: no fixation point at this pose: %s (vergence %.6g deg; the "
                 "optical axes must not be parallel)\n",
                 gazestab::kin::to_string(status), head_deg[5]);
    return 1;
  }
  fmt::print("{{\"x_fp\": {}, \"J_E\": {}, \"J_TN\": {}, \"x_imu\": {}, \"R_imu\": {}, "
             "\"o_left\": {}, \"o_right\": {}}}\n",
             vector_json(d.x_fp), matrix_json(d.J_E), matrix_json(d.J_TN), vector_json(d.x_imu),
             matrix_json(d.R_root_imu), vector_json(d.o_left), vector_json(d.o_right));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Kinematics of the iCub torso, neck and eyes at one pose, as JSON.", "gazestab-kin"};
  gazestab::cli::apply(app, "gazestab-kin");
  std::string robot_file;
  std::vector<double> torso_deg{0.0, 0.0, 0.0};
  std::vector<double> head_deg;
  app.add_option("--robot", robot_file, "robot description (config/robots/*.toml)")->required();
  app.add_option("--torso", torso_deg, "torso yaw roll pitch, deg, within the joints' limits")
      ->expected(3)
      ->allow_extra_args(false)
      ->check(gazestab::cli::finite());
  app.add_option("--head", head_deg,
                 "neck pitch roll yaw, eyes tilt version vergence, deg, within the joints' limits")
      ->required()
      ->default_str("")  // no default to show
      ->expected(6)
      ->allow_extra_args(false)
      ->check(gazestab::cli::finite());
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;
  return gazestab::cli::run("gazestab-kin", [&] {
    return print_pose(gazestab::load_robot_description(robot_file), torso_deg, head_deg);
  });
}
