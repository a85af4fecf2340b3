// gazestab-kin: the kinematics of one pose as one JSON object, for checks and scripts.
//   gazestab-kin --robot config/robots/icub-v2.toml --torso YAW ROLL PITCH
//                --head NP NR NY TILT VERSION VERGENCE
// Angles in degrees, robot-part order. Output (root frame, metres, radians): x_fp, J_E (rows x y z,
// columns tilt version vergence), J_TN (rows vx vy vz wx wy wz, columns torso yaw roll pitch,
// neck pitch roll yaw), x_imu, R_imu, o_left, o_right. Exit 1 when the fixation point is
// undefined (parallel optical axes), 2 when the robot description is refused.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <numbers>
#include <string>
#include <vector>

#include "config/robot_loader.hpp"
#include "kinematics/head_kinematics.hpp"
#include "common/version.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Kinematics of the iCub torso, neck and eyes at one pose, as JSON."};
  app.set_version_flag("--version", gazestab::version_line("gazestab-kin"));
  std::string robot_file;
  std::vector<double> torso_deg{0.0, 0.0, 0.0};
  std::vector<double> head_deg;
  app.add_option("--robot", robot_file, "robot description (config/robots/*.toml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--torso", torso_deg, "torso yaw roll pitch, deg (default 0 0 0)")
      ->expected(3)
      ->allow_extra_args(false);
  app.add_option("--head", head_deg,
                 "neck pitch roll yaw, eyes tilt version vergence, deg")
      ->required()
      ->expected(6)
      ->allow_extra_args(false);
  CLI11_PARSE(app, argc, argv);

  gazestab::RobotDescription robot;
  try {
    robot = gazestab::load_robot_description(robot_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gazestab-kin: %s\n", e.what());
    return 2;
  }

  constexpr double kDeg = std::numbers::pi / 180.0;
  gazestab::kin::JointVector q;
  q << torso_deg[0], torso_deg[1], torso_deg[2], head_deg[0], head_deg[1], head_deg[2],
      head_deg[3], head_deg[4], head_deg[5];
  q *= kDeg;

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
