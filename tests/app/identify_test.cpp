// gazestab identify on the simulated head: a plant the model was not tuned to is recovered within
// the tolerances (10 %, dead times 3 ms), and runs that cannot be trusted are refused.
#include "app/identify.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <toml++/toml.h>

#include "app/settings.hpp"
#include "common/child_process.hpp"
#include "sim/sim_transport.hpp"

namespace gazestab::app {
namespace {

Settings sim_settings() { return load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml"); }

/// The plant of the acceptance test: nothing like the model's defaults.
sim::SimParams untuned_plant(const Settings& s) {
  sim::SimParams p = to_sim_params(s, 0);
  p.neck.gain = 0.9;
  p.neck.Tw_s = 0.019;
  p.neck.zeta = 0.35;
  p.neck.dead_time_s = 0.033;
  p.eyes.Tw_s = 0.010;
  p.eyes.zeta = 0.55;
  p.eyes.dead_time_s = 0.013;
  p.imu_extra_latency_s = 0.012;  // after the MTx (a USB converter's timer)
  return p;
}

IdentifyReport run(const Settings& s, const sim::SimParams& p, loop::Transport* via = nullptr) {
  sim::SimTransport transport(s.robot, p, 3, sim::TorsoScript{});
  std::atomic<bool> stop{false};
  return identify(s, via != nullptr ? *via : transport, true, stop);
}

void expect_within(const ident::Estimate& e, double truth, double tolerance, const char* what) {
  EXPECT_NEAR(e.value, truth, tolerance) << what;
}

TEST(Identify, RecoversAPlantItWasNotTunedTo) {
  const Settings s = sim_settings();
  const sim::SimParams p = untuned_plant(s);
  const IdentifyReport r = run(s, p);
  EXPECT_TRUE(r.distrust.empty()) << r.distrust.front();
  expect_within(r.neck_gain, 0.9, 0.09, "neck K");
  expect_within(r.neck_natural_period_s, 0.019, 0.0019, "neck Tw");
  expect_within(r.neck_damping, 0.35, 0.035, "neck zeta");
  expect_within(r.neck_dead_time_s, 0.033, 0.003, "neck Td");
  expect_within(r.eye_gain, 1.0, 0.1, "eye K");
  expect_within(r.eye_natural_period_s, 0.010, 0.001, "eye Tw");
  expect_within(r.eye_damping, 0.55, 0.055, "eye zeta");
  expect_within(r.eye_dead_time_s, 0.013, 0.003, "eye Td");
  // The model's sensing latency: the board cycle + the MTx's processing and serial time + 12 ms.
  expect_within(r.sensing_latency_s, 0.005 + 0.012, 0.003, "sensing latency");
  // Each axis alone too (the model keys combine them).
  for (int i = 0; i < 3; ++i) {
    const auto& j = r.joints[static_cast<std::size_t>(i)];
    EXPECT_NEAR(j.natural_period_s.value, 0.019, 0.0019) << i;
    EXPECT_NEAR(j.gyro->params.natural_period_s, 0.019, 0.0019) << "gyro " << i;
    EXPECT_NEAR(j.encoders.params.natural_period_s, 0.019, 0.0019) << "encoders " << i;
  }
  EXPECT_TRUE(r.axes_differ.empty());
}

/// A settings file in the temp directory: config/sim.toml with `extra` laid over it.
struct TempFiles {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("identify-" + std::to_string(::getpid()));
  std::filesystem::path config = dir / "plant.toml";
  std::filesystem::path out = dir / "model.toml";
  explicit TempFiles(const std::string& extra) {
    std::filesystem::create_directories(dir);
    std::ofstream(config) << "include = \"" GAZESTAB_SOURCE_DIR "/config/sim.toml\"\n" << extra;
  }
  ~TempFiles() { std::filesystem::remove_all(dir); }
  int identify() const {
    test::ChildProcess child({GAZESTAB_EXE, "identify", "--config", config.string(), "--out", out.string()},
                             test::stdout_to((dir / "stdout.txt").string()));
    return child.wait();
  }
};

/// The acceptance check on the written file: `gazestab identify` on the simulated head with the
/// untuned plant set through [sim.plant], its [estimation] keys against the plant.
TEST(IdentifyCli, WritesTheModelKeysOfAnUntunedPlantWithinTolerance) {
  const TempFiles f(
      "[sim.plant]\nneck_gain = 0.9\nneck_natural_period_ms = 19.0\nneck_damping = 0.35\n"
      "neck_dead_time_ms = 33.0\neye_natural_period_ms = 10.0\neye_damping = 0.55\n"
      "eye_dead_time_ms = 13.0\nimu_extra_latency_ms = 12.0\n");
  ASSERT_EQ(f.identify(), 0);
  const auto file = toml::parse_file(f.out.string());
  const auto key = [&](const char* k) { return file["estimation"][k].value_or(-1.0); };
  EXPECT_NEAR(key("model_neck_gain"), 0.9, 0.09);
  EXPECT_NEAR(key("model_neck_natural_period_ms"), 19.0, 1.9);
  EXPECT_NEAR(key("model_neck_damping"), 0.35, 0.035);
  EXPECT_NEAR(key("model_neck_dead_time_ms"), 33.0, 3.0);
  EXPECT_NEAR(key("model_eye_gain"), 1.0, 0.1);
  EXPECT_NEAR(key("model_eye_natural_period_ms"), 10.0, 1.0);
  EXPECT_NEAR(key("model_eye_damping"), 0.55, 0.055);
  EXPECT_NEAR(key("model_eye_dead_time_ms"), 13.0, 3.0);
  EXPECT_NEAR(key("model_sensing_latency_ms"), 5.0 + 12.0, 3.0);
  // The record: each key's confidence, each axis' fits.
  EXPECT_GT(file["identification"]["model_neck_natural_period_ms_95"].value_or(0.0), 0.0);
  EXPECT_LT(file["identification"]["model_neck_natural_period_ms_95"].value_or(1.0), 0.95);
  EXPECT_GT(file["identification"]["neck_yaw"]["gyro"]["samples"].value_or(0), 100);
  // A settings file itself: the plant's settings with the identified model.
  const Settings loaded = load_settings(f.out);
  EXPECT_NEAR(loaded.controller.estimation.model.neck_natural_period_s, key("model_neck_natural_period_ms") / 1e3, 1e-7);
  EXPECT_NEAR(loaded.sim.plant.neck.Tw_s, 0.019, 1e-9);
}

/// An eye plant without dead time fits just under the boards' cycle: the written dead time is 0,
/// not a negative number the settings would refuse (seed 14 of --plant-spread 0.3 wrote -0.014).
TEST(IdentifyCli, APlantWithoutDeadTimeWritesAFileTheSettingsAccept) {
  const TempFiles f("[sim.plant]\neye_dead_time_ms = 0.0\n");
  ASSERT_EQ(f.identify(), 0);
  const Settings loaded = load_settings(f.out);
  EXPECT_GE(loaded.controller.estimation.model.eye_dead_time_s, 0.0);
  EXPECT_LT(loaded.controller.estimation.model.eye_dead_time_s, 0.003);
}

TEST(IdentifyCli, RefusesAPlantThatDoesNotMoveAndWritesNothing) {
  const TempFiles f("[sim.plant]\nneck_gain = 0.2\n");  // the neck follows a fifth of its commands
  EXPECT_EQ(f.identify(), 3);
  EXPECT_FALSE(std::filesystem::exists(f.out));
}

/// The simulated head without its IMU's bytes.
class NoImu final : public loop::Transport {
 public:
  explicit NoImu(loop::Transport& t) : t_(t) {}
  hal::IoResult can_send(const hal::CanFrame& f) noexcept override { return t_.can_send(f); }
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    return t_.can_receive_batch(out);
  }
  const hal::CanBusStatus& can_status() const noexcept override { return t_.can_status(); }
  std::ptrdiff_t imu_read(std::span<std::uint8_t>, std::int64_t&) noexcept override { return 0; }
  bool imu_write(std::span<const std::uint8_t>) noexcept override { return true; }
  void advance_to(std::int64_t t) noexcept override { t_.advance_to(t); }

 private:
  loop::Transport& t_;
};

TEST(Identify, RefusesWithoutTheImu) {
  const Settings s = sim_settings();
  sim::SimTransport transport(s.robot, to_sim_params(s, 0), 1, sim::TorsoScript{});
  NoImu no_imu(transport);
  std::atomic<bool> stop{false};
  try {
    identify(s, no_imu, true, stop);
    FAIL() << "identify ran without an IMU";
  } catch (const IdentifyRefused& e) {
    EXPECT_NE(std::string(e.what()).find("IMU"), std::string::npos) << e.what();
  }
  // The safe stop: every head board back in position mode.
  for (int i = 0; i < kNumHeadJoints; ++i) {
    EXPECT_EQ(transport.head().boards().mode(static_cast<Joint>(kNumTorsoJoints + i)),
              icub_can::ControlMode::position);
  }
}

TEST(Identify, DistrustsANeckThatDoesNotMove) {
  const Settings s = sim_settings();
  sim::SimParams p = to_sim_params(s, 0);
  p.neck.gain = 0.02;
  const IdentifyReport r = run(s, p);
  ASSERT_FALSE(r.distrust.empty());
  EXPECT_NE(r.distrust.front().find("moved"), std::string::npos) << r.distrust.front();
}

TEST(Identify, RefusesAPoseWithoutRoom) {
  const Settings s = sim_settings();
  sim::SimParams p = to_sim_params(s, 0);
  p.initial_q_deg[index(Joint::neck_roll)] = 19.0;  // 1 deg from its limit
  EXPECT_THROW(run(s, p), IdentifyRefused);
}

// ---- identify --torso ---------------------------------------------------------------------------

sim::TorsoScript exp_a_torso() {
  sim::TorsoScript script;
  script.self_motion = true;
  return script;
}

TorsoIdentifyReport run_torso(const Settings& s, double plant_tau_s, const sim::TorsoScript& script,
                              double duration_s = kIdentifyTorsoDurationS) {
  sim::SimParams p = to_sim_params(s, 0);
  p.torso.tau_s = plant_tau_s;
  sim::SimTransport transport(s.robot, p, 3, script);
  std::atomic<bool> stop{false};
  return identify_torso(s, transport, true, duration_s, stop);
}

/// The model's 50 ms against plants slower and faster: each recovered within its stated 95 %
/// half-width and within 5 % of the truth, from Exp A's torso as its host commands it.
TEST(IdentifyTorso, RecoversThePlantsTimeConstantFromItsHostsMotion) {
  const Settings s = sim_settings();
  ASSERT_DOUBLE_EQ(s.controller.estimation.model.torso_time_constant_s, 0.05);
  for (const double tau : {0.065, 0.035}) {
    const TorsoIdentifyReport r = run_torso(s, tau, exp_a_torso());
    EXPECT_TRUE(r.distrust.empty()) << r.distrust.front();
    EXPECT_TRUE(r.left_out.empty());
    EXPECT_NEAR(r.time_constant_s.value, tau, r.time_constant_s.half_width_95) << tau;
    EXPECT_NEAR(r.time_constant_s.value, tau, 0.05 * tau) << tau;
    EXPECT_GT(r.time_constant_s.half_width_95, 0.0);
    EXPECT_NEAR(r.gain.value, 1.0, 0.02);
    EXPECT_LT(r.dead_time_s.value, 0.002);  // the boards' next 1 ms cycle, no plant dead time
    for (const auto& j : r.joints) {
      EXPECT_TRUE(j.excited);
      EXPECT_NEAR(j.fit.params.time_constant_s, tau, 0.05 * tau);
    }
  }
}

TEST(IdentifyTorso, RefusesATorsoThatDidNotMove) {
  const Settings s = sim_settings();
  // The simulated host starts 4 s in: a 3 s record holds its silence only.
  const TorsoIdentifyReport r = run_torso(s, 0.05, exp_a_torso(), 3.0);
  ASSERT_EQ(r.distrust.size(), 1U);
  EXPECT_NE(r.distrust.front().find("did not move enough"), std::string::npos) << r.distrust.front();
  EXPECT_NE(r.distrust.front().find("torso_roll 0 command steps"), std::string::npos) << r.distrust.front();
}

TEST(IdentifyTorso, StopsSafelyWithoutTorsoCommands) {
  const Settings s = sim_settings();
  sim::SimTransport transport(s.robot, to_sim_params(s, 0), 1, sim::TorsoScript{});  // no torso host
  std::atomic<bool> stop{false};
  try {
    identify_torso(s, transport, true, 10.0, stop);
    FAIL() << "identify --torso ran without torso commands";
  } catch (const IdentifyRefused& e) {
    EXPECT_NE(std::string(e.what()).find("no VELOCITY_MOVE to the torso"), std::string::npos) << e.what();
  }
  for (int i = 0; i < kNumHeadJoints; ++i) {
    EXPECT_EQ(transport.head().boards().mode(static_cast<Joint>(kNumTorsoJoints + i)),
              icub_can::ControlMode::position);
  }
}

TEST(IdentifyTorsoCli, WritesTheTorsoTimeConstantAsASettingsFile) {
  TempFiles f("[sim.plant]\ntorso_time_constant_ms = 65.0\n");
  test::ChildProcess child({GAZESTAB_EXE, "identify", "--config", f.config.string(), "--out", f.out.string(),
                            "--torso"},
                           test::stdout_to((f.dir / "stdout.txt").string()));
  ASSERT_EQ(child.wait(), 0);
  const auto file = toml::parse_file(f.out.string());
  const double tau = file["estimation"]["model_torso_time_constant_s"].value_or(-1.0);
  EXPECT_NEAR(tau, 0.065, 0.05 * 0.065);
  EXPECT_GT(file["identification"]["model_torso_time_constant_s_95"].value_or(0.0), 0.0);
  EXPECT_TRUE(file["identification"]["torso_pitch"]["excited"].value_or(false));
  const Settings loaded = load_settings(f.out);
  EXPECT_NEAR(loaded.controller.estimation.model.torso_time_constant_s, tau, 1e-9);
  EXPECT_NEAR(loaded.sim.plant.torso.tau_s, 0.065, 1e-9);
}

TEST(IdentifyTorsoCli, RefusesATorsoThatDidNotMoveAndWritesNothing) {
  TempFiles f("");
  test::ChildProcess child({GAZESTAB_EXE, "identify", "--config", f.config.string(), "--out", f.out.string(),
                            "--torso", "--torso-duration", "3"},
                           test::stdout_to((f.dir / "stdout.txt").string()));
  EXPECT_EQ(child.wait(), 3);
  EXPECT_FALSE(std::filesystem::exists(f.out));
}

}  // namespace
}  // namespace gazestab::app
