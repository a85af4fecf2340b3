#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/settings.hpp"
#include "config/config_error.hpp"
#include "loop/bus_load.hpp"

namespace gazestab::app {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config";

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Loads `base` with `from` replaced by `to`, written beside the original so that the relative
/// robot path still resolves; returns the refusal.
ConfigError refusal(const std::string& base, const std::string& from, const std::string& to) {
  std::string text = read_text(kConfig / base);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const auto file = kConfig / (".test-" + std::to_string(::getpid()) + "-" + base);
  std::ofstream(file) << text;
  try {
    load_settings(file);
  } catch (const ConfigError& e) {
    std::filesystem::remove(file);
    return e;
  }
  std::filesystem::remove(file);
  ADD_FAILURE() << "accepted: " << from << " -> " << to;
  return ConfigError("", "", "");
}

TEST(Settings, BothShippedConfigsLoad) {
  const auto robot = load_settings(kConfig / "gazestab.toml");
  EXPECT_EQ(robot.transport, TransportKind::hardware);
  EXPECT_EQ(robot.can_iface, "can0");
  EXPECT_EQ(robot.imu_port.port, "/dev/ttyS0");
  EXPECT_EQ(robot.controller.estimation.source, est::Source::kff);
  EXPECT_EQ(robot.controller.stabilization.law, stab::Law::decoupled);
  const auto sim = load_settings(kConfig / "sim.toml");
  EXPECT_EQ(sim.transport, TransportKind::sim);
  EXPECT_EQ(sim.sim.torso_motion, "exp_a");
}

TEST(Settings, RefusesUnknownKeyWithItsName) {
  const auto e = refusal("gazestab.toml", "[loop]\n", "[loop]\nrate = 100\n");
  EXPECT_EQ(e.key(), "loop.rate");
  EXPECT_EQ(e.reason(), "unknown key");
}

TEST(Settings, RefusesMisspelledChoice) {
  const auto e = refusal("gazestab.toml", "source = \"kff\"", "source = \"kf\"");
  EXPECT_EQ(e.key(), "estimation.source");
  EXPECT_NE(e.reason().find("none, kff, ifb, fused"), std::string::npos);
}

TEST(Settings, RefusesOutOfRange) {
  const auto e = refusal("gazestab.toml", "priority = 80", "priority = 120");
  EXPECT_EQ(e.key(), "loop.priority");
}

TEST(Settings, RefusesMissingKey) {
  const auto e = refusal("gazestab.toml", "timeout_ms = 40", "");
  EXPECT_EQ(e.key(), "imu.timeout_ms");
}

TEST(Settings, RefusesABrokenRobotDescriptionNamingIt) {
  const auto e = refusal("gazestab.toml", "robot = \"robots/icub-v2.toml\"", "robot = \"robots/none.toml\"");
  EXPECT_EQ(e.key(), "robot");
}

TEST(Settings, RefusesCommandsSlowerThanTheBoardWatchdog) {
  const auto e = refusal("gazestab.toml", "command_divider = 1", "command_divider = 10");
  EXPECT_EQ(e.key(), "can.board_velocity_timeout_ms");
}

TEST(Settings, RefusesAnImuLayoutWithoutGyro) {
  const auto e = refusal("gazestab.toml", "output_settings = 0x00000001", "output_settings = 0x00000021");
  EXPECT_EQ(e.key(), "imu.output_settings");
}

TEST(Settings, RefusesASimSectionOnTheRobot) {
  const auto e = refusal("gazestab.toml", "[log]", "[sim]\nseed = 1\n[log]");
  EXPECT_EQ(e.key(), "sim");
}

TEST(BusLoad, FrameBitsWithWorstCaseStuffing) {
  EXPECT_EQ(loop::can_frame_bits(8), 135);
  EXPECT_EQ(loop::can_frame_bits(5), 105);
}

TEST(BusLoad, TheRobotConfigurationIsAboutAFifth) {
  const auto s = load_settings(kConfig / "gazestab.toml");
  const auto load = loop::bus_load(s.robot, 100.0, kNumHeadJoints);
  // 6 x 100 Hz x 105 bit + 3 x 200 Hz x 135 bit + 2 x 250 Hz x 135 bit = 211.5 kbit/s.
  EXPECT_DOUBLE_EQ(load.command_bits_per_s, 63000.0);
  EXPECT_DOUBLE_EQ(load.broadcast_bits_per_s, 148500.0);
  EXPECT_NEAR(load.fraction, 0.2115, 1e-12);
}

TEST(BusLoad, A1kHzCommandStreamIsRefused) {
  const auto e = refusal("gazestab.toml", "rate_hz = 100.0", "rate_hz = 1000.0");
  EXPECT_EQ(e.key(), "loop.rate_hz");
  EXPECT_NE(e.reason().find("bus load 78 %"), std::string::npos) << e.reason();
}

TEST(BusLoad, A1kHzLoopWithCommandsAt100HzIsAccepted) {
  std::string text = read_text(kConfig / "gazestab.toml");
  text.replace(text.find("rate_hz = 100.0"), 15, "rate_hz = 1000.0");
  text.replace(text.find("command_divider = 1"), 19, "command_divider = 10");
  const auto file = kConfig / (".test-" + std::to_string(::getpid()) + "-1khz.toml");
  std::ofstream(file) << text;
  EXPECT_NO_THROW(load_settings(file));
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace gazestab::app
