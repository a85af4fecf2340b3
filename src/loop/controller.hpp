// One control cycle of the gaze stabilizer: read -> kinematics -> estimate -> stabilize -> write.
// Devices (the bus, the MTx, the boards' lifecycle, the safe stop at exit) are the head I/O
// layer's (head_io.hpp); the controller sees a HeadState and hands back a HeadCommand, and the
// safe state is decided in one function (safe_reason) from what it saw.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "robot/robot_description.hpp"
#include "estimation/estimator.hpp"
#include "kinematics/head_kinematics.hpp"
#include "loop/head_io.hpp"
#include "loop/transport.hpp"
#include "stabilization/stabilizer.hpp"
#include "xsens_mt/mt_config.hpp"

namespace gazestab::loop {

/// Settings keys, units, ranges and defaults: settings schema (src/app/settings_schema.cpp).
struct ControllerParams {
  double rate_hz = 100.0;            ///< cycles per second
  int command_divider = 1;           ///< VELOCITY_MOVE frames every N cycles
  double command_accel_deg_s2 = 0;   ///< VELOCITY_MOVE acceleration field (0: the boards' 1)
  int board_velocity_timeout_ms = 100;  ///< SET_VEL_TIMEOUT: the boards' watchdog
  std::int64_t encoder_timeout_ns = 50'000'000;
  std::int64_t imu_timeout_ns = 40'000'000;
  std::int64_t torso_command_timeout_ns = 150'000'000;  ///< older torso commands count as 0
  /// Vergence used by the kinematics is at least this (the original clamped at 1 deg) so the
  /// fixation point stays defined while the eyes are parallel.
  double kinematics_vergence_min_rad = 0.017453292519943295;
  bool configure_imu = true;         ///< run the MT configuration sequence at start
  xsens::MtConfig imu{};
  double gyro_range_rad_s = 20.943951023931955;  ///< gyro samples beyond it are rejected
  EncoderPlausibilityParams encoders{};          ///< positions outside the limits or jumping
  /// The head boards' enable retries, timeouts and back-off ([can.boards]).
  BoardLifecycleParams boards{};
  int setup_frames_per_cycle = kSetupFramesPerCycle;  ///< enable/query frames per cycle, whole head
  /// Another host's commands to a head group stop ours until they stopped this long.
  std::int64_t foreign_command_quiet_ns = 2'000'000'000;
  /// The head joints' motion against our commands ([can.boards] plausibility_*); its plant
  /// models and period come from estimation.model and rate_hz.
  MotionPlausibilityParams plausibility{};
  est::EstimatorParams estimation{};
  stab::StabilizerParams stabilization{};
};

/// The head I/O layer's parameters for these settings (the IMU configured only for a source
/// that reads it).
HeadIoParams head_io_params(const ControllerParams& p);

enum class Phase : std::uint8_t { configuring_imu, waiting_for_sensors, calibrating, running };

/// Why the references are zero this cycle (none = stabilizing).
enum class SafeReason : std::uint8_t {
  none, starting, stale_encoders, board_not_in_velocity, board_fault, bus_off, non_finite,
  imu_config_failed,
  board_failed,  ///< a head board did not reach velocity mode within its retries (retried after a back-off)
  implausible_motion,  ///< a head joint does not move as commanded (the plausibility monitor)
  foreign_commands,    ///< another host sends VELOCITY_MOVE / SET_CONTROL_MODE to a head joint
  implausible_encoders,  ///< a joint's positions are rejected (encoder_plausibility.hpp)
  disabled,              ///< by a control command (head boards in position mode)
};

const char* to_string(Phase phase) noexcept;
const char* to_string(SafeReason reason) noexcept;

/// What one cycle did, for the log ring (trivially copyable).
struct CycleReport {
  std::uint64_t cycle = 0;
  std::int64_t t_ns = 0;
  Phase phase = Phase::configuring_imu;
  SafeReason safe = SafeReason::starting;
  est::Source source = est::Source::none;  ///< active source after any fall-back
  est::Source configured = est::Source::none;  ///< the source asked for (settings or a command)
  kin::KinStatus kin = kin::KinStatus::ok;
  stab::StabStatus stab = stab::StabStatus::ok;
  bool commands_sent = false;
  std::array<float, 3> x_fp{};
  std::array<float, 6> x_fp_dot{};         ///< v (m/s), w (rad/s)
  std::array<float, kNumHeadJoints> cmd_deg_s{};
  std::array<float, kNumJoints> q_deg{};
  std::uint32_t can_frames = 0;
  std::uint32_t imu_samples = 0;
  est::GuardStatus guard{};  ///< the stability guard after this cycle's estimate
  std::array<BoardReport, kNumHeadJoints> boards{};  ///< each head axis' lifecycle
  std::array<ForeignCommand, kNumHeadGroups> foreign{};  ///< the latest foreign command per group
  std::array<bool, kNumHeadGroups> foreign_active{};     ///< within the quiet time
  SensorHealth sensors{};    ///< implausible encoders and gyro, the IMU port and configuration
  ImplausibleMotion implausible{};  ///< the plausibility monitor's latest trip
};

/// Failure counters, one per kind; monotonic.
struct ControllerCounters {
  std::uint64_t safe_cycles = 0;
  HeadIoCounters io{};  ///< the bus, the IMU port, the boards' retries
};

class GazeController {
 public:
  /// Validates nothing new (settings are validated when loaded); builds every workspace.
  GazeController(const RobotDescription& robot, const ControllerParams& params);

  /// One cycle at monotonic time `now_ns`. Real-time safe: no heap, no syscalls but the
  /// transport's non-blocking ones, no logging. The head boards are enabled from the first
  /// cycles on (head_io.hpp), paced inside the cycle.
  const CycleReport& cycle(Transport& transport, std::int64_t now_ns) noexcept;
  /// The safe state at exit through the I/O layer, one frame per call (see HeadIo::shutdown_step);
  /// false when done. Not real-time safe in that the caller sleeps between calls.
  bool shutdown_step(Transport& transport) noexcept { return io_.shutdown_step(transport); }

  // Operator commands (the control socket), applied between cycles. Real-time safe.
  /// Disabled: zero references, the head boards to position mode, the sensors still read (see
  /// HeadIo::set_enabled); enabled again: the boards' enable sequence, then stabilization.
  void set_enabled(bool enabled) noexcept { io_.set_enabled(enabled); }
  bool enabled() const noexcept { return io_.enabled(); }
  /// Another estimation source. One that reads the IMU configures it first if it was not, and
  /// calibrates the gyro bias if it is not yet (the start-up phases again; references zero).
  void set_source(est::Source source) noexcept;
  /// Captures the fixation point of now as the one the position hold pulls back to.
  void hold() noexcept { stabilizer_.set_reference(kin_data_.x_fp); }
  /// The stabilization depth from the next cycle, m; 0 = the fixation point (Stabilizer::set_depth).
  void set_depth(double depth_m) noexcept { stabilizer_.set_depth(depth_m); }

  Phase phase() const noexcept { return phase_; }
  const CycleReport& report() const noexcept { return report_; }
  ControllerCounters counters() const noexcept { return {safe_cycles_, io_.counters()}; }
  const HeadIo& io() const noexcept { return io_; }
  const ImuInput& imu() const noexcept { return io_.imu(); }
  const est::Estimator& estimator() const noexcept { return estimator_; }
  const stab::Stabilizer& stabilizer() const noexcept { return stabilizer_; }
  const kin::HeadKinematicsData& kinematics() const noexcept { return kin_data_; }
  const xsens::MtConfigurator& imu_configurator() const noexcept { return io_.imu_configurator(); }
  const ControllerParams& params() const noexcept { return params_; }
  /// False while the configured source needs the IMU and it has never been ready.
  bool imu_requirement_met() const noexcept;

 private:
  void update_kinematics(const HeadState& head) noexcept;
  void advance_phase(const HeadState& head) noexcept;
  /// The one place the safe state is decided: the first reason, in order of precedence, why the
  /// references must be zero this cycle, from what the head reported, the phase, the
  /// kinematics and (once computed) the command.
  SafeReason safe_reason(const HeadState& head) const noexcept;
  void stabilize(const HeadState& head) noexcept;
  void fill_report(const HeadState& head, bool commands_sent) noexcept;
  /// MTx sampling period: SetPeriod counts 1/115200 s.
  double imu_period_s() const noexcept { return params_.imu.period / 115200.0; }

  ControllerParams params_;
  double dt_;
  HeadIo io_;
  est::Estimator estimator_;
  stab::Stabilizer stabilizer_;
  kin::HeadKinematics kinematics_;
  kin::HeadKinematicsData kin_data_;
  kin::KinStatus kin_status_ = kin::KinStatus::ok;
  kin::JointVector q_ = kin::JointVector::Zero();
  stab::StabilizerCommand command_{};
  Phase phase_ = Phase::configuring_imu;
  SafeReason safe_ = SafeReason::starting;
  std::uint64_t cycle_index_ = 0;
  std::uint64_t safe_cycles_ = 0;
  CycleReport report_{};
  /// io_.board_changes() when report_.boards was filled (none yet: it never equals a real sum first).
  std::uint32_t reported_board_changes_ = ~std::uint32_t{0};
};

}  // namespace gazestab::loop
