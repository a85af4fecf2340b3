#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/settings.hpp"
#include "app/settings_paths.hpp"
#include "config/config_error.hpp"
#include "loop/bus_load.hpp"
#include "common/read_text.hpp"

namespace gazestab::app {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config";

using test::read_text;

/// 1-based line of the first occurrence of `text` in config/`name`.
int line_of(const std::string& name, const std::string& text) {
  const std::string all = read_text(kConfig / name);
  const auto at = all.find(text);
  EXPECT_NE(at, std::string::npos) << text;
  return 1 + static_cast<int>(std::count(all.begin(), all.begin() + static_cast<long>(at), '\n'));
}

/// Writes `text` as config/.test-PID-`name` (beside the shipped files, so relative paths
/// resolve) and removes it when the guard goes.
struct TempConfig {
  std::filesystem::path path;
  TempConfig(const std::string& name, const std::string& text)
      : path(kConfig / (".test-" + std::to_string(::getpid()) + "-" + name)) {
    std::ofstream(path) << text;
  }
  ~TempConfig() { std::filesystem::remove(path); }
  std::string file_name() const { return path.filename().string(); }
};

ConfigError refusal_of(const std::filesystem::path& file) {
  try {
    load_settings(file);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted " << file;
  return ConfigError("", "", "");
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
  EXPECT_EQ(e.reason(), "unknown key 'rate' (did you mean 'rate_hz'?)");
}

TEST(Settings, NamesATypoAsItselfNotTheKeyItHidesAsMissing) {
  const auto e = refusal("gazestab.toml", "rate_hz = 100.0", "rate_hx = 100.0");
  EXPECT_EQ(e.key(), "loop.rate_hx");
  EXPECT_EQ(e.reason(), "unknown key 'rate_hx' (did you mean 'rate_hz'?)");
  EXPECT_EQ(e.line(), line_of("gazestab.toml", "rate_hz = 100.0"));
  // Unknown keys are checked in every section before any value is read.
  const auto later = refusal("gazestab.toml", "dls_lambda_max = 0.1", "dls_lambda_mx = 0.1");
  EXPECT_EQ(later.key(), "stabilization.dls_lambda_mx");
  const auto section = refusal("gazestab.toml", "[stabilization]", "[stabilisation]");
  EXPECT_EQ(section.reason(), "unknown key 'stabilisation' (did you mean 'stabilization'?)");
}

TEST(Settings, RefusesARobotDescriptionSayingItIsNotSettings) {
  const ConfigError e = refusal_of(kConfig / "robots/icub-v2.toml");
  EXPECT_EQ(e.key(), "");
  EXPECT_NE(e.reason().find("this is a robot description (config/robots/*.toml), not settings"), std::string::npos)
      << e.reason();
  EXPECT_TRUE(std::string(e.what()).ends_with("icub-v2.toml: " + e.reason())) << e.what();
}

TEST(Settings, RefusalsCarryTheLineOfTheKey) {
  const auto range = refusal("gazestab.toml", "priority = 80", "priority = 120");
  EXPECT_EQ(range.line(), line_of("gazestab.toml", "priority = 80"));
  EXPECT_NE(std::string(range.what()).find(".toml:" + std::to_string(range.line()) + ": loop.priority: "),
            std::string::npos) << range.what();
  // A check across keys too (the semantic refusals).
  const auto watchdog = refusal("gazestab.toml", "command_divider = 1", "command_divider = 10");
  EXPECT_EQ(watchdog.line(), line_of("gazestab.toml", "board_velocity_timeout_ms = 100"));
  // A missing key has no line.
  EXPECT_EQ(refusal("gazestab.toml", "timeout_ms = 40", "").line(), 0);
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

TEST(Settings, SummaryPeriodZeroTurnsTheLineOffBelowATenthOnlyZero) {
  std::string text = read_text(kConfig / "gazestab.toml");
  const std::string from = "summary_period_s = 1.0";
  ASSERT_NE(text.find(from), std::string::npos);
  const TempConfig off("summary-off.toml", text.replace(text.find(from), from.size(), "summary_period_s = 0"));
  EXPECT_EQ(load_settings(off.path).log.summary_period_s, 0.0);
  EXPECT_EQ(refusal("gazestab.toml", from, "summary_period_s = 0.05").key(), "log.summary_period_s");
  EXPECT_EQ(refusal("gazestab.toml", from, "summary_period_s = -1").key(), "log.summary_period_s");
}

TEST(SettingsPaths, TheSettingsDirectoryFollowsTheExecutablesPrefix) {
  EXPECT_EQ(settings_dir_of("/usr/bin/gazestab"), "/etc/gazestab");
  EXPECT_EQ(settings_dir_of("/usr/local/bin/gazestab"), "/usr/local/etc/gazestab");
  EXPECT_EQ(settings_dir_of("/tmp/p/bin/gazestab-slip"), "/tmp/p/etc/gazestab");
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

namespace gazestab::app {
namespace {

// --- include: config/sim.toml is an overlay on config/gazestab.toml --------------------------------

TEST(Overlay, SimTomlNamesOnlyWhatDiffersAndInheritsTheRest) {
  const std::string text = read_text(kConfig / "sim.toml");
  EXPECT_NE(text.find("include = \"gazestab.toml\""), std::string::npos);
  EXPECT_EQ(text.find("[stabilization]"), std::string::npos);  // all of it inherited
  EXPECT_EQ(text.find("model_neck_gain"), std::string::npos);
  const auto robot = load_settings(kConfig / "gazestab.toml");
  const auto sim = load_settings(kConfig / "sim.toml");
  EXPECT_EQ(sim.robot_file, robot.robot_file);  // relative to gazestab.toml, where it is written
  EXPECT_EQ(sim.transport, TransportKind::sim);
  EXPECT_EQ(sim.rt.cpu, -1);
  EXPECT_EQ(sim.controller.estimation.source, est::Source::fused);
  EXPECT_EQ(sim.log.file, "");
  EXPECT_EQ(sim.controller.rate_hz, robot.controller.rate_hz);
  EXPECT_EQ(sim.rt.priority, robot.rt.priority);
  EXPECT_EQ(sim.controller.estimation.model.neck_gain, robot.controller.estimation.model.neck_gain);
  EXPECT_EQ(sim.controller.stabilization.law, robot.controller.stabilization.law);
}

TEST(Overlay, ARefusalNamesTheFileWhereTheBadKeyIs) {
  // In the overlay: the overlay is named.
  const TempConfig top("top.toml", "include = \"gazestab.toml\"\n[loop]\npriority = 120\n");
  const auto e = refusal_of(top.path);
  EXPECT_EQ(e.file(), top.path.string());
  EXPECT_EQ(e.key(), "loop.priority");
  EXPECT_EQ(e.line(), 3);
  // In the base: the base is named, with its line.
  std::string base_text = read_text(kConfig / "gazestab.toml");
  base_text.replace(base_text.find("priority = 80"), 13, "priority = 120");
  const TempConfig base("base.toml", base_text);
  const TempConfig over("over.toml", "include = \"" + base.file_name() + "\"\ntransport = \"hardware\"\n");
  const auto b = refusal_of(over.path);
  EXPECT_EQ(b.file(), base.path.string());
  EXPECT_EQ(b.line(), line_of("gazestab.toml", "priority = 80"));
  // An unknown key in the overlay, with its suggestion.
  const TempConfig typo("typo.toml", "include = \"gazestab.toml\"\n[imu]\nretires = 3\n");
  const auto t = refusal_of(typo.path);
  EXPECT_EQ(t.file(), typo.path.string());
  EXPECT_EQ(t.reason(), "unknown key 'retires' (did you mean 'retries'?)");
}

TEST(Overlay, OverlayValuesReplaceTheBasesAndSimNeedsTheSimTransport) {
  const TempConfig top("top.toml", "include = \"sim.toml\"\n[sim]\nseed = 7\n[loop]\nrate_hz = 200.0\n");
  const auto s = load_settings(top.path);
  EXPECT_EQ(s.sim.seed, 7u);
  EXPECT_EQ(s.sim.torso_motion, "exp_a");
  EXPECT_EQ(s.controller.rate_hz, 200.0);
  EXPECT_EQ(s.controller.estimation.source, est::Source::fused);  // from sim.toml
  const TempConfig hw("hw.toml", "include = \"sim.toml\"\ntransport = \"hardware\"\n");
  EXPECT_EQ(refusal_of(hw.path).key(), "sim");
}

TEST(Overlay, RefusesMissingBasesAndCycles) {
  const TempConfig missing("missing.toml", "include = \"no-such-base.toml\"\n");
  const auto m = refusal_of(missing.path);
  EXPECT_EQ(m.key(), "include");
  EXPECT_EQ(m.file(), missing.path.string());
  EXPECT_NE(m.reason().find("no-such-base.toml"), std::string::npos) << m.reason();
  const std::string a_name = ".test-" + std::to_string(::getpid()) + "-cycle-a.toml";
  const TempConfig b("cycle-b.toml", "include = \"" + a_name + "\"\n");
  const TempConfig a("cycle-a.toml", "include = \"" + b.file_name() + "\"\n");
  const auto c = refusal_of(a.path);
  EXPECT_EQ(c.key(), "include");
  EXPECT_NE(c.reason().find("include cycle"), std::string::npos) << c.reason();
}

TEST(Settings, TheStabilizationDepthIsTheFixationPointOrADistanceInRange) {
  EXPECT_EQ(load_settings(kConfig / "sim.toml").controller.stabilization.depth_m, 0.0);
  const TempConfig wall("depth.toml", "include = \"sim.toml\"\n[stabilization]\ndepth_m = 0.94\n");
  EXPECT_DOUBLE_EQ(load_settings(wall.path).controller.stabilization.depth_m, 0.94);
  const TempConfig word("depth-word.toml", "include = \"sim.toml\"\n[stabilization]\ndepth_m = \"fixation_point\"\n");
  EXPECT_EQ(load_settings(word.path).controller.stabilization.depth_m, 0.0);
  for (const char* bad : {"0.05", "25.0", "\"wall\"", "0"}) {
    const TempConfig f("depth-bad.toml", std::string("include = \"sim.toml\"\n[stabilization]\ndepth_m = ") + bad + "\n");
    EXPECT_EQ(refusal_of(f.path).key(), "stabilization.depth_m") << bad;
  }
}

TEST(SimPlant, DefaultsAreTheDocumentedHeadAndKeysReachTheSimulatedPlantOnly) {
  const auto nominal = load_settings(kConfig / "sim.toml");
  const auto p0 = to_sim_params(nominal, 0);
  EXPECT_EQ(p0.neck.Tw_s, kNeckResponse.natural_period_s);
  EXPECT_EQ(p0.eyes.dead_time_s, kEyeResponse.dead_time_s);
  EXPECT_EQ(p0.imu_extra_latency_s, 0.0);
  EXPECT_FALSE(p0.imu_sample_phase_s.has_value());  // random per seed
  const TempConfig f("plant.toml",
                     "include = \"sim.toml\"\n[sim.plant]\nneck_gain = 0.9\nneck_natural_period_ms = 20.8\n"
                     "neck_damping = 0.35\nneck_dead_time_ms = 37\neye_natural_period_ms = 10\n"
                     "torso_time_constant_ms = 65\nimu_extra_latency_ms = 16\nimu_sample_phase = 2.5\n");
  const auto s = load_settings(f.path);
  const auto p = to_sim_params(s, 0);
  EXPECT_EQ(p.neck.gain, 0.9);
  EXPECT_DOUBLE_EQ(p.neck.Tw_s, 0.0208);
  EXPECT_EQ(p.neck.zeta, 0.35);
  EXPECT_DOUBLE_EQ(p.neck.dead_time_s, 0.037);
  EXPECT_DOUBLE_EQ(p.eyes.Tw_s, 0.010);
  EXPECT_EQ(p.eyes.zeta, kEyeResponse.damping);
  EXPECT_DOUBLE_EQ(p.torso.tau_s, 0.065);
  EXPECT_DOUBLE_EQ(p.imu_extra_latency_s, 0.016);
  ASSERT_TRUE(p.imu_sample_phase_s.has_value());
  EXPECT_DOUBLE_EQ(*p.imu_sample_phase_s, 0.0025);
  // The controller's model does not follow the plant.
  EXPECT_EQ(s.controller.estimation.model.neck_natural_period_s,
            nominal.controller.estimation.model.neck_natural_period_s);
}

TEST(SimPlant, RefusesUnknownKeysWordsAndPhasesBeyondASamplePeriod) {
  const TempConfig typo("typo.toml", "include = \"sim.toml\"\n[sim.plant]\nneck_gian = 0.9\n");
  const auto t = refusal_of(typo.path);
  EXPECT_EQ(t.key(), "sim.plant.neck_gian");
  EXPECT_NE(t.reason().find("neck_gain"), std::string::npos) << t.reason();
  const TempConfig word("word.toml", "include = \"sim.toml\"\n[sim.plant]\nimu_sample_phase = \"randm\"\n");
  EXPECT_EQ(refusal_of(word.path).key(), "sim.plant.imu_sample_phase");
  // 512 Hz: a sample period of 1.95 ms.
  const TempConfig fast("fast.toml",
                        "include = \"sim.toml\"\n[imu]\nperiod = 225\n[sim.plant]\nimu_sample_phase = 3.0\n");
  const auto e = refusal_of(fast.path);
  EXPECT_EQ(e.key(), "sim.plant.imu_sample_phase");
  EXPECT_NE(e.reason().find("1.95 ms"), std::string::npos) << e.reason();
  const TempConfig hw("hw-plant.toml", "include = \"gazestab.toml\"\n[sim.plant]\nneck_gain = 0.9\n");
  EXPECT_EQ(refusal_of(hw.path).key(), "sim");
}

TEST(Settings, RefusesAGuardRetryWithinItsWindow) {
  const TempConfig f("guard.toml", "include = \"sim.toml\"\n[estimation]\nguard_window_s = 1.0\nguard_retry_s = 0.8\n");
  const auto e = refusal_of(f.path);
  EXPECT_EQ(e.key(), "estimation.guard_retry_s");
  EXPECT_NE(e.reason().find("guard_window_s"), std::string::npos) << e.reason();
}

// --- enum names: one array per enum -----------------------------------------------------------

TEST(EnumNames, ToStringAndTheSettingsChoicesComeFromTheArrays) {
  for (std::size_t i = 0; i < est::kSourceNames.size(); ++i) {
    EXPECT_EQ(est::to_string(static_cast<est::Source>(i)), est::kSourceNames[i]);
  }
  for (std::size_t i = 0; i < stab::kLawNames.size(); ++i) {
    EXPECT_EQ(stab::to_string(static_cast<stab::Law>(i)), stab::kLawNames[i]);
  }
  // Every name of the array is accepted and lands on its enum value.
  for (std::size_t i = 0; i < stab::kLawSettingNames.size(); ++i) {
    std::string text = read_text(kConfig / "gazestab.toml");
    text.replace(text.find("control = \"neck_eyes\""), 21,
                 "control = \"" + std::string(stab::kLawSettingNames[i]) + "\"");
    const TempConfig f("law.toml", text);
    EXPECT_EQ(load_settings(f.path).controller.stabilization.law, static_cast<stab::Law>(i));
  }
  for (std::size_t i = 0; i < est::kSourceNames.size(); ++i) {
    const TempConfig f("source.toml", "include = \"gazestab.toml\"\n[estimation]\nsource = \"" +
                                          std::string(est::kSourceNames[i]) + "\"\n");
    EXPECT_EQ(load_settings(f.path).controller.estimation.source, static_cast<est::Source>(i));
  }
}

TEST(Defaults, AnOptionalKeyLeftOutTakesTheSchemasDefault) {
  std::string text = read_text(kConfig / "gazestab.toml");
  for (const std::string key : {"lock_memory = true", "configure = true", "integral_neck = true"}) {
    const auto at = text.find(key);
    text.erase(at, text.find('\n', at) - at);
  }
  const TempConfig f("defaults.toml", text);
  const auto s = load_settings(f.path);
  EXPECT_TRUE(s.rt.lock_memory);
  EXPECT_TRUE(s.controller.configure_imu);
  EXPECT_FALSE(s.controller.stabilization.integral_neck);  // the default, not the file's true
}

}  // namespace
}  // namespace gazestab::app
