#include "config/robot_loader.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "config/toml_reader.hpp"

namespace gazestab {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

template <std::size_t N>
void copy_name(std::array<char, N>& out, const std::string& in, config::TableReader& r,
               std::string_view key) {
  if (in.empty() || in.size() >= N) r.fail(key, fmt::format("must be 1..{} characters", N - 1));
  std::copy(in.begin(), in.end(), out.begin());
}

DhLink read_link(config::TableReader& row) {
  row.refuse_unknown({"joint", "A", "D", "alpha_deg", "offset_deg", "min_deg", "max_deg"});
  DhLink link;
  link.A = row.number("A", -1.0, 1.0);
  link.D = row.number("D", -1.0, 1.0);
  link.alpha = row.number("alpha_deg", -180.0, 180.0) * kDeg;
  link.offset = row.number("offset_deg", -180.0, 180.0) * kDeg;
  link.min = row.number("min_deg", -180.0, 180.0) * kDeg;
  link.max = row.number("max_deg", -180.0, 180.0) * kDeg;
  if (link.min >= link.max) row.fail("max_deg", "must be greater than min_deg");
  return link;
}

template <std::size_t N>
std::array<DhLink, N> read_chain(config::TableReader& kin, std::string_view key,
                                 const std::array<std::string_view, N>& joints) {
  auto rows = kin.tables(key, N);
  std::array<DhLink, N> chain{};
  for (std::size_t i = 0; i < N; ++i) {
    const std::string joint = rows[i].string("joint");
    if (joint != joints[i]) {
      rows[i].fail("joint", fmt::format("'{}' where the chain needs '{}'", joint, joints[i]));
    }
    chain[i] = read_link(rows[i]);
  }
  return chain;
}

/// The torso rows may come in any order of the three torso joints (v1/v2 reverse the part
/// order, v3 does not); their names define torso_chain_from_part.
std::array<std::string_view, 3> read_torso_order(config::TableReader& kin,
                                                 RobotDescription& robot) {
  auto tables = kin.tables("torso", kNumTorsoJoints);
  std::array<std::string_view, 3> order{};
  std::array<bool, 3> seen{};
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const std::string joint = tables[i].string("joint");
    const auto* it = std::find(kJointNames.begin(), kJointNames.begin() + kNumTorsoJoints, joint);
    const auto part = static_cast<std::size_t>(it - kJointNames.begin());
    if (part >= static_cast<std::size_t>(kNumTorsoJoints) || seen[part]) {
      tables[i].fail("joint", fmt::format("'{}' is not a torso joint or is repeated", joint));
    }
    seen[part] = true;
    order[i] = kJointNames[part];
    robot.torso_chain_from_part[i] = static_cast<std::uint8_t>(part);
  }
  return order;
}

HeadKinematicsModel read_kinematics(config::TableReader kin, RobotDescription& robot) {
  kin.refuse_unknown({"H0", "eye_HN", "imu_HN", "torso", "neck", "left_eye", "right_eye", "imu"});
  const auto torso_chain = read_torso_order(kin, robot);
  HeadKinematicsModel m;
  m.H0 = kin.transform("H0");
  m.eye_HN = kin.transform("eye_HN");
  m.imu_HN = kin.transform("imu_HN");
  m.torso = read_chain<3>(kin, "torso", torso_chain);
  m.neck = read_chain<3>(kin, "neck", {"neck_pitch", "neck_roll", "neck_yaw"});
  m.left_eye = read_chain<2>(kin, "left_eye", {"eyes_tilt", "left_pan"});
  m.right_eye = read_chain<2>(kin, "right_eye", {"eyes_tilt", "right_pan"});
  m.imu = read_chain<6>(kin, "imu",
                        {torso_chain[0], torso_chain[1], torso_chain[2], "neck_pitch",
                         "neck_roll", "neck_yaw"});
  return m;
}

void check_part(config::TableReader& parts, std::string_view key, std::size_t first,
                std::size_t count) {
  const auto names = parts.strings(key, count);
  for (std::size_t i = 0; i < count; ++i) {
    if (names[i] != kJointNames[first + i]) {
      parts.fail(key, fmt::format("entry {} is '{}', expected '{}' (robot-part order)", i,
                                  names[i], kJointNames[first + i]));
    }
  }
}

JointSpec read_joint(config::TableReader j) {
  j.refuse_unknown({"min_deg", "max_deg", "max_vel_deg_s", "can_address", "can_axis", "encoder", "zero_deg", "vel_shift"});
  JointSpec spec;
  spec.min_deg = j.number("min_deg", -180.0, 180.0);
  spec.max_deg = j.number("max_deg", -180.0, 180.0);
  if (spec.min_deg >= spec.max_deg) j.fail("max_deg", "must be greater than min_deg");
  spec.max_vel_deg_s = j.number("max_vel_deg_s", 1.0, 2000.0);
  spec.can.address = static_cast<std::uint8_t>(j.integer("can_address", 1, 14));
  spec.can.axis = static_cast<std::uint8_t>(j.integer("can_axis", 0, 1));
  spec.can.encoder = j.number("encoder", -1e6, 1e6);
  if (std::abs(spec.can.encoder) < 1e-6) j.fail("encoder", "must not be zero");
  spec.can.zero_deg = j.number("zero_deg", -360.0, 360.0);
  spec.can.vel_shift = static_cast<std::uint8_t>(j.integer("vel_shift", 0, 16));
  return spec;
}

void read_joints(config::TableReader joints, RobotDescription& robot) {
  joints.refuse_unknown({kJointNames.begin(), kJointNames.end()});
  for (int i = 0; i < kNumJoints; ++i) {
    const auto key = kJointNames[static_cast<std::size_t>(i)];
    robot.joints[static_cast<std::size_t>(i)] = read_joint(joints.table(key));
  }
  for (int a = 0; a < kNumJoints; ++a) {
    for (int b = a + 1; b < kNumJoints; ++b) {
      const auto& ca = robot.joints[static_cast<std::size_t>(a)].can;
      const auto& cb = robot.joints[static_cast<std::size_t>(b)].can;
      if (ca.address == cb.address && ca.axis == cb.axis) {
        joints.fail(kJointNames[static_cast<std::size_t>(b)],
                    fmt::format("CAN address {} axis {} is already {}", cb.address, cb.axis,
                                kJointNames[static_cast<std::size_t>(a)]));
      }
    }
  }
}

void read_can(config::TableReader can, RobotDescription& robot) {
  can.refuse_unknown({"bitrate", "boards"});
  robot.can_bitrate = static_cast<std::uint32_t>(can.integer("bitrate", 10000, 1000000));
  auto boards = can.tables("boards", 0);
  if (boards.size() > static_cast<std::size_t>(kMaxBoards)) {
    can.fail("boards", fmt::format("at most {} boards", kMaxBoards));
  }
  for (std::size_t i = 0; i < boards.size(); ++i) {
    BoardSpec& b = robot.boards[i];
    boards[i].refuse_unknown({"address", "firmware", "position_period_ms"});
    b.address = static_cast<std::uint8_t>(boards[i].integer("address", 1, 14));
    copy_name(b.firmware, boards[i].string("firmware"), boards[i], "firmware");
    b.position_period_ms =
        static_cast<std::uint16_t>(boards[i].integer("position_period_ms", 1, 1000));
  }
  robot.num_boards = static_cast<int>(boards.size());
  for (const auto& joint : robot.joints) {
    const auto end = robot.boards.cbegin() + robot.num_boards;
    if (std::none_of(robot.boards.cbegin(), end,
                     [&](const BoardSpec& b) { return b.address == joint.can.address; })) {
      can.fail("boards", fmt::format("no board at address {}, used by a joint",
                                     joint.can.address));
    }
  }
}

}  // namespace

RobotDescription load_robot_description(const std::filesystem::path& file) {
  const toml::table root_table = config::parse_file(file);
  if (root_table["robot"].is_string()) {
    throw ConfigError(file.string(), "",
                      "this is a settings file, not a robot description (config/robots/*.toml): its robot "
                      "key names the robot description");
  }
  config::TableReader root(root_table, file.string(), "");
  // Unknown keys are refused before any key is read, table by table, so that a typo is named
  // as itself (with the closest known key), not as the key it hides, missing.
  root.refuse_unknown({"robot", "parts", "kinematics", "joints", "can"});
  RobotDescription robot;

  auto meta = root.table("robot");
  meta.refuse_unknown({"name"});
  copy_name(robot.name, meta.string("name"), meta, "name");

  auto parts = root.table("parts");
  parts.refuse_unknown({"torso", "head"});
  check_part(parts, "torso", 0, kNumTorsoJoints);
  check_part(parts, "head", kNumTorsoJoints, kNumHeadJoints);

  robot.kin = read_kinematics(root.table("kinematics"), robot);
  read_joints(root.table("joints"), robot);
  read_can(root.table("can"), robot);
  return robot;
}

}  // namespace gazestab
