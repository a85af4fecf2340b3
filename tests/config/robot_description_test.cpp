#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "config/config_error.hpp"
#include "config/robot_loader.hpp"
#include "common/read_text.hpp"

namespace gazestab {
namespace {

const std::filesystem::path kRobots = std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/robots";

using test::read_text;

/// Writes the v2 description with `from` replaced by `to` (which must occur) and loads it.
ConfigError refusal(const std::string& from, const std::string& to) {
  std::string text = read_text(kRobots / "icub-v2.toml");
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const auto file = std::filesystem::temp_directory_path() /
                    ("gazestab-bad-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                     ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".toml");
  std::ofstream(file) << text;
  try {
    load_robot_description(file);
  } catch (const ConfigError& e) {
    std::filesystem::remove(file);
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    return e;
  }
  std::filesystem::remove(file);
  ADD_FAILURE() << "accepted a bad file: " << from << " -> " << to;
  return ConfigError("", "", "");
}

TEST(RobotDescription, LoadsBothVersions) {
  const auto v1 = load_robot_description(kRobots / "icub-v1.toml");
  const auto v2 = load_robot_description(kRobots / "icub-v2.toml");
  EXPECT_STREQ(v2.name.data(), "icub-v2");
  EXPECT_DOUBLE_EQ(v2.kin.torso[2].D, -0.2233);
  EXPECT_DOUBLE_EQ(v1.kin.torso[2].D, -0.1933);
  EXPECT_DOUBLE_EQ(v2.kin.imu[5].D, 0.1108);
  EXPECT_DOUBLE_EQ(v1.kin.imu[5].A, 0.0225);
  EXPECT_DOUBLE_EQ(v2.kin.left_eye[0].D, -0.034);
  EXPECT_DOUBLE_EQ(v2.kin.imu_HN(2, 3), 0.0066);
  EXPECT_EQ(v2.torso_chain_from_part, (std::array<std::uint8_t, 3>{2, 1, 0}));
  const auto& version = v2.joint(Joint::eyes_version);
  EXPECT_EQ(version.can.address, 3);
  EXPECT_EQ(version.can.axis, 0);
  EXPECT_DOUBLE_EQ(version.can.encoder, 568.88);
  EXPECT_DOUBLE_EQ(v2.joint(Joint::neck_roll).can.encoder, -11.375);
  EXPECT_EQ(v2.joint(Joint::torso_pitch).can.address, 6);
  EXPECT_DOUBLE_EQ(v2.joint(Joint::neck_pitch).max_deg, 22.0);
  EXPECT_EQ(v2.num_boards, 5);
  EXPECT_EQ(v2.boards[4].position_period_ms, 4);
}

TEST(RobotDescription, RefusesMissingKey) {
  const auto e = refusal(",  vel_shift = 8 }\nneck_roll", " }\nneck_roll");
  EXPECT_EQ(e.key(), "joints.neck_pitch.vel_shift");
  EXPECT_NE(e.reason().find("missing"), std::string::npos);
}

TEST(RobotDescription, RefusesMisspelledKeyAsItselfBeforeTheKeyItHidesAsMissing) {
  const auto e = refusal("alpha_deg = 90.0,  offset_deg = 0.0,   min_deg = -22.0",
                         "alpha_deg = 90.0,  ofset_deg = 0.0,   min_deg = -22.0");
  EXPECT_EQ(e.key(), "kinematics.torso[0].ofset_deg");
  EXPECT_EQ(e.reason(), "unknown key 'ofset_deg' (did you mean 'offset_deg'?)");
  EXPECT_GT(e.line(), 0);
  const auto name = refusal("name = \"icub-v2\"", "nme = \"icub-v2\"");
  EXPECT_EQ(name.key(), "robot.nme");
  EXPECT_EQ(name.reason(), "unknown key 'nme' (did you mean 'name'?)");
  const auto joint = refusal("neck_yaw      = {", "neck_yw      = {");
  EXPECT_EQ(joint.reason(), "unknown key 'neck_yw' (did you mean 'neck_yaw'?)");
}

TEST(RobotDescription, RefusesSettingsGivenForARobotDescriptionSayingSo) {
  try {
    load_robot_description(std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/gazestab.toml");
    ADD_FAILURE() << "settings accepted as a robot description";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("this is a settings file, not a robot description"), std::string::npos)
        << e.what();
  }
}

TEST(RobotDescription, AnUnreadableFileIsRefusedWithTheErrnoText) {
  try {
    load_robot_description(kRobots / "no-such-robot.toml");
    ADD_FAILURE() << "a missing file loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.reason(), "cannot be opened for reading: No such file or directory");
    EXPECT_NE(std::string(e.what()).find("no-such-robot.toml: cannot be opened"), std::string::npos) << e.what();
  }
}

TEST(RobotDescription, RefusesUnknownKey) {
  const auto e = refusal("[can]\n", "[can]\nbaudrate = 1000000\n");
  EXPECT_EQ(e.key(), "can.baudrate");
  EXPECT_TRUE(e.reason().starts_with("unknown key 'baudrate'")) << e.reason();
  EXPECT_GT(e.line(), 0);
}

TEST(RobotDescription, RefusesUnknownSection) {
  const auto e = refusal("[parts]", "[extras]\nx = 1\n[parts]");
  EXPECT_EQ(e.key(), "extras");
}

TEST(RobotDescription, RefusesOutOfRange) {
  const auto e = refusal("can_address = 5", "can_address = 15");
  EXPECT_EQ(e.key(), "joints.torso_yaw.can_address");
  EXPECT_NE(e.reason().find("out of range"), std::string::npos);
}

TEST(RobotDescription, RefusesWrongType) {
  const auto e = refusal("bitrate = 1000000", "bitrate = \"1M\"");
  EXPECT_EQ(e.key(), "can.bitrate");
}

TEST(RobotDescription, RefusesWrongJointOrder) {
  const auto e = refusal("head = [\"neck_pitch\", \"neck_roll\"", "head = [\"neck_roll\", \"neck_pitch\"");
  EXPECT_EQ(e.key(), "parts.head");
}

TEST(RobotDescription, RefusesDuplicateCanAxis) {
  const auto e = refusal("can_address = 2, can_axis = 1", "can_address = 2, can_axis = 0");
  EXPECT_EQ(e.key(), "joints.eyes_tilt");
}

TEST(RobotDescription, RefusesNonRigidTransform) {
  const auto e = refusal("H0 = [[0.0, -1.0", "H0 = [[0.5, -1.0");
  EXPECT_EQ(e.key(), "kinematics.H0");
}

TEST(RobotDescription, RefusesInvertedLimits) {
  const auto e = refusal("min_deg = -40.0, max_deg = 22.0", "min_deg = 40.0, max_deg = 22.0");
  EXPECT_EQ(e.key(), "joints.neck_pitch.max_deg");
}

TEST(RobotDescription, RefusesSyntaxErrorWithLine) {
  const auto e = refusal("[can]", "[can");
  EXPECT_NE(e.key().find("line"), std::string::npos);
}

TEST(RobotDescription, RefusesMissingFile) {
  EXPECT_THROW(load_robot_description("/nonexistent/robot.toml"), ConfigError);
}

}  // namespace
}  // namespace gazestab
