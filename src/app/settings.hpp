// Runtime settings of the daemon (config/gazestab.toml, config/sim.toml): loaded and validated
// once at start; a bad key is refused with file, line, key and reason. Keys, units, ranges and
// defaults: the settings schema (app/settings_schema.hpp), which drives the loader and the
// reference comments of config/gazestab.toml.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "app/timing_log_file.hpp"
#include "robot/robot_description.hpp"
#include "loop/controller.hpp"
#include "os/rt_thread.hpp"
#include "serial/serial_port.hpp"
#include "sim/sim_params.hpp"

namespace gazestab::app {

enum class TransportKind { hardware, sim };
/// Names of TransportKind, by value (the top-level `transport` key).
/// [loop] rate_hz and `gazestab bench-loop --rate`: the range both accept (4 kHz is the highest
/// rate docs/performance.md measures the loop at).
inline constexpr double kMinLoopRateHz = 10.0;
inline constexpr double kMaxLoopRateHz = 4000.0;

inline constexpr std::array<std::string_view, 2> kTransportNames{"hardware", "sim"};
/// The simulated torso host's motions (SimSettings::torso_motion).
inline constexpr std::array<std::string_view, 2> kTorsoMotionNames{"none", "exp_a"};

struct SerialSettings {
  std::string port;
  int baud = static_cast<int>(hal::SerialConfig{}.baud);  ///< the port's defaults: gazestab-imu's too
  int stop_bits = static_cast<int>(hal::SerialConfig{}.stop_bits);
};

/// The timing log's file, size limit and rotation, the once-a-second line, and how far the log
/// thread may fall behind the loop.
struct LogSettings : TimingLogSettings {
  double summary_period_s = 1.0;
  double buffer_s = 4.0;  ///< the records of this many seconds of cycles fit in the log's ring
};

struct ControlSettings {
  std::string socket;  ///< the control socket's path; empty = none
};

/// The simulated plant ([sim.plant]); the controller's model stays [estimation] model_*.
struct SimPlantSettings {
  sim::JointDynamics neck = sim::kNeckDynamics;
  sim::JointDynamics eyes = sim::kEyeDynamics;
  sim::JointDynamics torso = sim::kTorsoDynamics;
  double imu_extra_latency_s = 0.0;
  std::optional<double> imu_sample_phase_s{};  ///< empty: random per seed
};

struct SimSettings {
  std::uint64_t seed = 1;
  bool ideal = false;
  std::string torso_motion = "exp_a";  ///< none | exp_a: the Exp A torso waypoints, looped
  SimPlantSettings plant{};
};

struct Settings {
  std::filesystem::path file;
  std::uint64_t digest = 0;  ///< FNV-1a of the effective settings (includes merged), as TOML
  std::filesystem::path robot_file;
  RobotDescription robot;
  TransportKind transport = TransportKind::hardware;
  loop::ControllerParams controller;
  hal::RtSettings rt;
  std::string can_iface;
  double max_bus_load = 0.5;
  SerialSettings imu_port;
  LogSettings log;
  ControlSettings control;
  SimSettings sim;
};

/// Throws ConfigError (file, line, key, reason) for a missing, unknown, mistyped or out-of-range
/// key, an unreadable robot description, or a bus load above max_bus_load. `file` may start with
/// `include = "BASE.toml"` (relative to it; config/sim.toml over config/gazestab.toml): its keys
/// replace the base's, and a refusal names the file where the key is written.
Settings load_settings(const std::filesystem::path& file);

/// What a valid configuration may still trip over when it runs here (check-config prints them):
/// a timing log in a directory that does not exist yet.
std::vector<std::string> settings_warnings(const Settings& settings);

/// The simulated head's parameters for these settings: the [sim] section, and an MTx that
/// streams what [imu] configures (waiting for the configuration sequence when imu.configure).
sim::SimParams to_sim_params(const Settings& settings, std::int64_t start_ns);

}  // namespace gazestab::app
