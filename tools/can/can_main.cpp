// gazestab-can: iCub motor-control CAN frames as text, for cansend/candump pipelines. --robot
// is the program's option: before or after the subcommand (docs/cli.md).
//
//   gazestab-can --robot R velocity JOINT DEG_PER_S [--accel DEG_PER_S2]
//       prints the joint's VELOCITY_MOVE frame as cansend reads it, e.g.
//       gazestab-can velocity --robot config/robots/icub-v2.toml eyes_version 10   ->  003#1CB0050100
//       A speed beyond the joint's max_vel_deg_s or what the frame carries (32767 units of
//       2^-vel_shift ticks/ms), an acceleration beyond what it carries, or a non-finite number is
//       refused (exit 2).
//   gazestab-can --robot R mode JOINT MODE        (idle, position, velocity, ...)  ->  003#0902
//   gazestab-can --robot R decode [FILE|-]
//       reads a candump -L log (or plain ID#DATA lines) and prints one line per frame:
//       "0.012345 POSITION neck_pitch=1.234 neck_roll=-0.500" (seconds since the first frame);
//       extended, remote and error frames in candump's notation ("EXTENDED 1F334455#1122",
//       "ERRORFRAME 20000040#... bus-off"). On stderr: each skipped line with its number and
//       reason, then the counts. Exit 2 when no line decoded, 1 when the file cannot be read.
//
// Exit status (docs/cli.md): 0 on success, 1 on an unreadable file, 2 on a refused argument or
// robot description, or on input with no frame in it.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "candump_format.hpp"
#include "common/cli.hpp"
#include "common/input_error.hpp"
#include "config/robot_loader.hpp"
#include "frame_text.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"

namespace {

using namespace gazestab;

std::string joint_list() {
  std::string s;
  for (const auto n : kJointNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

Joint parse_joint(const std::string& text) {
  const auto j = joint_from_name(text);
  if (!j) throw InputError(fmt::format("JOINT: unknown joint '{}'; valid joints: {}", text, joint_list()));
  return *j;
}

/// Refuses a speed the joint cannot reach (max_vel_deg_s) or the frame cannot carry, and an
/// acceleration the frame cannot carry: either would be sent saturated, not as asked.
void check_velocity(const RobotDescription& robot, Joint j, double v, double a) {
  const JointSpec& spec = robot.joint(j);
  constexpr double kMaxUnits = 32767.0;  // the frame's int16
  const double frame_max = std::abs(icub_can::velocity_from_can(kMaxUnits, spec.can));
  const double max = std::min(spec.max_vel_deg_s, frame_max);
  if (std::abs(v) > max) {
    throw InputError(fmt::format("DEG_PER_S: {:g} deg/s is beyond {}'s {:g} deg/s ({})", v, name(j), max,
                                 max == frame_max ? "what VELOCITY_MOVE carries" : "max_vel_deg_s"));
  }
  // The acceleration's unit is the speed's per millisecond (icub_can_codec.hpp).
  const double accel_max = 1000.0 * frame_max;
  if (a > accel_max) {
    throw InputError(fmt::format("--accel: {:g} deg/s^2 is beyond what VELOCITY_MOVE carries for {} ({:g} deg/s^2)",
                                 a, name(j), accel_max));
  }
}

int print_velocity(const RobotDescription& robot, const std::string& joint, double v, double a) {
  const Joint j = parse_joint(joint);
  check_velocity(robot, j, v, a);
  fmt::print("{}\n", tools::frame_to_string(icub_can::velocity_move(robot.joint(j).can, v, a)));
  return 0;
}

int print_mode(const RobotDescription& robot, const std::string& joint, const std::string& mode_text) {
  const Joint j = parse_joint(joint);
  const auto mode = icub_can::control_mode_from_name(mode_text);
  if (!mode) {
    throw InputError(fmt::format("MODE: unknown control mode '{}' (idle, position, velocity, direct, ...)", mode_text));
  }
  const auto f = icub_can::encode_set_control_mode(icub_can::axis_address(robot.joint(j).can), *mode);
  fmt::print("{}\n", tools::frame_to_string(f));
  return 0;
}

/// What decode saw, printed on stderr at the end.
struct DecodeCounts {
  std::size_t lines = 0;
  std::size_t decoded = 0;
  std::size_t extended = 0;
  std::size_t remote = 0;
  std::size_t error = 0;
  std::size_t skipped = 0;

  void count(const tools::TextFrame& f) {
    ++decoded;
    extended += f.extended() && !f.remote() ? 1U : 0U;
    remote += f.remote() ? 1U : 0U;
    error += f.error() ? 1U : 0U;
  }
};

/// One line: a candump -L line (printed with its time since the first frame) or a bare ID#DATA.
/// Returns the reason it was skipped, TextError::none if decoded.
tools::TextError decode_line(std::string_view line, const JointMap& map, std::optional<std::int64_t>& t0,
                             DecodeCounts& counts) {
  line = line.substr(0, line.find_last_not_of(" \t\r") + 1);
  tools::LogFields fields;
  const bool logged = tools::split_log_line(line, fields) == tools::TextError::none;
  tools::TextFrame f;
  if (const auto e = tools::parse_frame_text(logged ? fields.frame : line, f); e != tools::TextError::none) {
    return logged || line.front() != '(' ? e : tools::TextError::not_log_line;
  }
  if (logged) {
    if (!t0) t0 = fields.time_ns;
    fmt::print("{:.6f} ", static_cast<double>(fields.time_ns - *t0) * 1e-9);
  }
  fmt::print("{}\n", tools::describe_frame(f, map));
  counts.count(f);
  return tools::TextError::none;
}

/// Exit 0 if a frame decoded, 2 if none did (nothing a candump log holds: bad input).
int decode_stream(const RobotDescription& robot, std::istream& in, const std::string& name) {
  const JointMap map(robot);
  std::optional<std::int64_t> t0;
  DecodeCounts counts;
  std::string line;
  while (std::getline(in, line)) {
    ++counts.lines;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (const auto e = decode_line(line, map, t0, counts); e != tools::TextError::none) {
      ++counts.skipped;
      fmt::print(stderr, "gazestab-can: {}:{}: skipped: {}: {}\n", name, counts.lines, tools::describe(e), line);
    }
  }
  fmt::print(stderr, "gazestab-can: {}: {} lines, {} frames decoded ({} extended, {} remote requests, {} error frames), {} skipped\n",
             name, counts.lines, counts.decoded, counts.extended, counts.remote, counts.error, counts.skipped);
  if (counts.decoded != 0) return 0;
  fmt::print(stderr, "gazestab-can: {}: no frame decoded\n", name);
  return 2;
}

int decode_file(const RobotDescription& robot, const std::string& file) {
  if (file == "-") return decode_stream(robot, std::cin, "stdin");
  std::ifstream in(file);
  if (!in) {
    fmt::print(stderr, "gazestab-can: {}: {}\n", file, std::strerror(errno));
    return 1;
  }
  return decode_stream(robot, in, file);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"iCub motor-control CAN frames as text (candump/cansend format)", "gazestab-can"};
  cli::apply(app, "gazestab-can");
  app.require_subcommand(1);
  std::string robot_file;
  std::string joint;
  double speed = 0.0;
  double accel = icub_can::kNoAccel;
  std::string mode;
  std::string file = "-";
  app.add_option("--robot", robot_file, "robot description (config/robots/*.toml)")->required();

  auto* vel = app.add_subcommand("velocity", "print a joint's VELOCITY_MOVE frame");
  vel->add_option("JOINT", joint, "joint name (neck_pitch ... eyes_vergence, torso_yaw ...)")->required();
  vel->add_option("DEG_PER_S", speed, "joint speed, deg/s (at most the joint's max_vel_deg_s)")
      ->required()
      ->check(cli::finite());
  vel->add_option("--accel", accel, "acceleration limit, deg/s^2 (0: none, sent as 1)")
      ->check(cli::finite_in(0.0, 1e12, "deg/s^2"));

  auto* mod = app.add_subcommand("mode", "print a joint's SET_CONTROL_MODE frame");
  mod->add_option("JOINT", joint, "joint name")->required();
  mod->add_option("MODE", mode, "idle, position, velocity, direct, forceIdle, ...")->required();

  auto* dec = app.add_subcommand("decode", "describe the frames of a candump -L log, one line each");
  dec->add_option("FILE", file, "log file, - for stdin");
  cli::list_program_options(app);

  if (const auto status = cli::parse(app, argc, argv)) return *status;
  return cli::run("gazestab-can", [&] {
    const RobotDescription robot = load_robot_description(robot_file);
    if (*vel) return print_velocity(robot, joint, speed, accel);
    if (*mod) return print_mode(robot, joint, mode);
    return decode_file(robot, file);
  });
}
