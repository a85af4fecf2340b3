// One control cycle of the gaze stabilizer and its lifecycle around it (validate at
// construction, enable the boards, cycle, safe stop). The controller sees only a Transport.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "robot/robot_description.hpp"
#include "estimation/estimator.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "kinematics/head_kinematics.hpp"
#include "loop/imu_input.hpp"
#include "loop/joint_feedback.hpp"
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
  est::EstimatorParams estimation{};
  stab::StabilizerParams stabilization{};
};

enum class Phase : std::uint8_t { configuring_imu, waiting_for_sensors, calibrating, running };

/// Why the references are zero this cycle (none = stabilizing).
enum class SafeReason : std::uint8_t {
  none, starting, stale_encoders, board_not_in_velocity, board_fault, bus_off, non_finite,
  imu_config_failed,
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
  kin::KinStatus kin = kin::KinStatus::ok;
  stab::StabStatus stab = stab::StabStatus::ok;
  bool commands_sent = false;
  std::array<float, 3> x_fp{};
  std::array<float, 6> x_fp_dot{};         ///< v (m/s), w (rad/s)
  std::array<float, kNumHeadJoints> cmd_deg_s{};
  std::array<float, kNumJoints> q_deg{};
  std::uint32_t can_frames = 0;
  std::uint32_t imu_samples = 0;
};

/// Failure counters, one per kind; monotonic.
struct ControllerCounters {
  std::uint64_t can_tx_refused = 0;
  std::uint64_t can_rx_errors = 0;
  std::uint64_t imu_read_errors = 0;
  std::uint64_t safe_cycles = 0;
};

class GazeController {
 public:
  static constexpr int kMaxFramesPerCycle = 256;
  static constexpr std::int64_t kModeQueryPeriodNs = 500'000'000;

  /// Validates nothing new (settings are validated when loaded); builds every workspace.
  GazeController(const RobotDescription& robot, const ControllerParams& params);

  /// Frames that prepare the head boards, in order: protocol handshake, velocity shift and
  /// timeout, velocity control mode. The caller paces them (the boards lose frames sent
  /// back to back). Not real-time safe only in that it is called once.
  int enable_frames(std::array<hal::CanFrame, 4 * kNumHeadJoints>& out) const;
  /// Zero velocity, then position mode, for every head joint (the safe state at exit).
  int disable_frames(std::array<hal::CanFrame, 2 * kNumHeadJoints>& out) const;

  /// One cycle at monotonic time `now_ns`. Real-time safe: no heap, no syscalls but the
  /// transport's non-blocking ones, no logging.
  const CycleReport& cycle(Transport& transport, std::int64_t now_ns) noexcept;

  Phase phase() const noexcept { return phase_; }
  const CycleReport& report() const noexcept { return report_; }
  const ControllerCounters& counters() const noexcept { return counters_; }
  const JointFeedback& feedback() const noexcept { return feedback_; }
  const ImuInput& imu() const noexcept { return imu_; }
  const est::Estimator& estimator() const noexcept { return estimator_; }
  const kin::HeadKinematicsData& kinematics() const noexcept { return kin_data_; }
  const xsens::MtConfigurator& imu_configurator() const noexcept { return imu_config_; }
  const ControllerParams& params() const noexcept { return params_; }

 private:
  void drain(Transport& transport, std::int64_t now_ns) noexcept;
  void advance_phase(Transport& transport, std::int64_t now_ns) noexcept;
  SafeReason check_safety(const Transport& transport, std::int64_t now_ns) const noexcept;
  /// Asks the head boards not known to be in velocity mode for their mode (GET_CONTROL_MODE),
  /// at most every kModeQueryPeriodNs: a lost STATUS frame then costs 0.5 s, not 5 s.
  void query_modes(Transport& transport, std::int64_t now_ns) noexcept;
  void update_kinematics() noexcept;
  void stabilize(std::int64_t now_ns) noexcept;
  void send_commands(Transport& transport) noexcept;
  void fill_report(std::int64_t now_ns) noexcept;
  /// MTx sampling period: SetPeriod counts 1/115200 s.
  double imu_period_s() const noexcept { return params_.imu.period / 115200.0; }

  const RobotDescription& robot_;
  ControllerParams params_;
  double dt_;
  JointMap map_;
  JointFeedback feedback_;
  ImuInput imu_;
  xsens::MtConfigurator imu_config_;
  est::Estimator estimator_;
  stab::Stabilizer stabilizer_;
  kin::HeadKinematicsData kin_data_;
  kin::KinStatus kin_status_ = kin::KinStatus::ok;
  kin::JointVector q_ = kin::JointVector::Zero();
  stab::StabilizerCommand command_{};
  Eigen::Vector3d sent_q_N_dot_ = Eigen::Vector3d::Zero();  ///< neck references last sent
  Phase phase_ = Phase::configuring_imu;
  SafeReason safe_ = SafeReason::starting;
  std::int64_t next_mode_query_ns_ = 0;
  std::uint64_t cycle_index_ = 0;
  std::uint32_t cycle_frames_ = 0;
  std::uint32_t cycle_imu_samples_ = 0;
  CycleReport report_{};
  ControllerCounters counters_{};
};

}  // namespace gazestab::loop
