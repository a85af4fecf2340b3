#include "loop/controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gazestab::loop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

bool needs_imu(est::Source source) {
  return source == est::Source::ifb || source == est::Source::fused;
}

Joint head_joint(int i) { return static_cast<Joint>(kNumTorsoJoints + i); }

bool finite(const stab::StabilizerCommand& c) { return c.q_N_dot.allFinite() && c.q_E_dot.allFinite(); }

}  // namespace

HeadIoParams head_io_params(const ControllerParams& p) {
  HeadIoParams io;
  io.command_divider = p.command_divider;
  io.command_accel_deg_s2 = p.command_accel_deg_s2;
  io.board_velocity_timeout_ms = p.board_velocity_timeout_ms;
  io.encoder_timeout_ns = p.encoder_timeout_ns;
  io.imu_timeout_ns = p.imu_timeout_ns;
  // kFF needs no IMU: a missing or silent MTx must not keep it from starting.
  io.configure_imu = p.configure_imu && needs_imu(p.estimation.source);
  io.imu = p.imu;
  io.gyro_range_rad_s = p.gyro_range_rad_s;
  io.encoders = p.encoders;
  io.boards = p.boards;
  io.setup_frames_per_cycle = p.setup_frames_per_cycle;
  io.foreign_command_quiet_ns = p.foreign_command_quiet_ns;
  io.plausibility = p.plausibility;
  io.plausibility.period_s = 1.0 / p.rate_hz;
  const auto& m = p.estimation.model;
  io.plausibility.neck = {m.neck_gain, m.neck_natural_period_s, m.neck_damping, m.neck_dead_time_s};
  io.plausibility.eyes = {m.eye_gain, m.eye_natural_period_s, m.eye_damping, m.eye_dead_time_s};
  return io;
}

const char* to_string(Phase phase) noexcept {
  switch (phase) {
    case Phase::configuring_imu: return "configuring IMU";
    case Phase::waiting_for_sensors: return "waiting for encoders and IMU";
    case Phase::calibrating: return "calibrating gyro bias";
    case Phase::running: return "running";
  }
  return "?";
}

const char* to_string(SafeReason reason) noexcept {
  switch (reason) {
    case SafeReason::none: return "none";
    case SafeReason::starting: return "starting";
    case SafeReason::stale_encoders: return "stale encoders";
    case SafeReason::board_not_in_velocity: return "a head board is not (yet) in velocity mode";
    case SafeReason::board_fault: return "a head board reports a fault";
    case SafeReason::bus_off: return "CAN bus-off";
    case SafeReason::non_finite: return "non-finite command";
    case SafeReason::imu_config_failed: return "IMU configuration failed";
    case SafeReason::board_failed: return "a head board did not enter velocity mode (retries used up)";
    case SafeReason::implausible_motion:
      return "a joint does not move as commanded (velocity scale or plant fault)";
    case SafeReason::foreign_commands: return "another host commands the head";
    case SafeReason::implausible_encoders:
      return "encoder positions implausible (outside the limits or jumping)";
    case SafeReason::disabled: return "disabled (control command; head boards in position mode)";
  }
  return "?";
}

GazeController::GazeController(const RobotDescription& robot, const ControllerParams& params)
    : params_(params),
      dt_(1.0 / params.rate_hz),
      io_(robot, head_io_params(params)),
      estimator_(params.estimation),
      stabilizer_(robot, params.stabilization),
      kinematics_(robot) {
  if (!head_io_params(params_).configure_imu) phase_ = Phase::waiting_for_sensors;
}

const CycleReport& GazeController::cycle(Transport& transport, std::int64_t now_ns) noexcept {
  const HeadState& head = io_.read(transport, now_ns);
  estimator_.set_imu_stale(!head.imu_fresh);
  update_kinematics(head);
  advance_phase(head);
  // The estimator and the stabilizer step only on safe inputs (their state must not integrate
  // anything else); then the command they produced is judged, by safe_reason's last check (the
  // others read nothing stabilize() changes).
  safe_ = safe_reason(head);
  if (safe_ == SafeReason::none) {
    stabilize(head);
    if (!finite(command_)) safe_ = SafeReason::non_finite;
  }
  if (safe_ != SafeReason::none) {
    command_ = stab::StabilizerCommand{};
    stabilizer_.reset();
    estimator_.reset_motion();
    ++safe_cycles_;
  }
  const bool sent = io_.write(transport, HeadCommand{command_.q_N_dot, command_.q_E_dot}, now_ns);
  fill_report(head, sent);
  ++cycle_index_;
  return report_;
}

void GazeController::advance_phase(const HeadState& head) noexcept {
  const bool imu_needed = needs_imu(params_.estimation.source);
  switch (phase_) {
    case Phase::configuring_imu:
      if (head.imu_configured) phase_ = Phase::waiting_for_sensors;
      break;
    case Phase::waiting_for_sensors:
      if (head.encoders_fresh && (!imu_needed || head.imu_fresh)) {
        phase_ = imu_needed ? Phase::calibrating : Phase::running;
      }
      break;
    case Phase::calibrating:
      if (head.new_gyro_samples > 0 &&
          estimator_.calibrate_bias(head.w_S, imu_period_s()) == est::BiasStatus::calibrated) {
        phase_ = Phase::running;
      }
      break;
    case Phase::running:
      break;
  }
}

void GazeController::set_source(est::Source source) noexcept {
  if (source == params_.estimation.source) return;
  params_.estimation.source = source;
  estimator_.set_source(source);
  if (!needs_imu(source)) return;
  if (params_.configure_imu && io_.start_imu_configuration()) {
    phase_ = Phase::configuring_imu;
  } else if (estimator_.bias().status() != est::BiasStatus::calibrated && phase_ != Phase::configuring_imu) {
    phase_ = Phase::waiting_for_sensors;
  }
}

SafeReason GazeController::safe_reason(const HeadState& head) const noexcept {
  if (!io_.enabled()) return SafeReason::disabled;
  // A configuration that fails while running (after a reconnect) only keeps the IMU stale.
  if (head.imu_config_failed && phase_ == Phase::configuring_imu) return SafeReason::imu_config_failed;
  if (phase_ != Phase::running) return SafeReason::starting;
  if (head.bus_off) return SafeReason::bus_off;
  if (!head.encoders_fresh) return SafeReason::stale_encoders;
  if (head.sensors.implausible_encoders != 0) return SafeReason::implausible_encoders;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto j = static_cast<std::size_t>(index(head_joint(i)));
    if (head.joints.fault[j] != 0 ||
        head.joints.mode[j] == static_cast<std::uint8_t>(icub_can::ControlMode::hwFault)) {
      return SafeReason::board_fault;
    }
  }
  if (head.any_foreign()) return SafeReason::foreign_commands;
  if (head.implausible_motion) return SafeReason::implausible_motion;
  if (head.any_board_failed()) return SafeReason::board_failed;
  if (!head.all_boards_streaming()) return SafeReason::board_not_in_velocity;
  if (kin_status_ == kin::KinStatus::non_finite_joints) return SafeReason::non_finite;
  if (!finite(command_)) return SafeReason::non_finite;
  return SafeReason::none;
}

bool GazeController::imu_requirement_met() const noexcept {
  return !needs_imu(params_.estimation.source) || io_.state().imu_ever_ready;
}

void GazeController::update_kinematics(const HeadState& head) noexcept {
  for (int i = 0; i < kNumJoints; ++i) q_(i) = head.joints.q_deg[static_cast<std::size_t>(i)] * kDeg;
  kin::JointVector q_kin = q_;
  auto& vergence = q_kin(index(Joint::eyes_vergence));
  vergence = std::max(vergence, params_.kinematics_vergence_min_rad);
  kin_status_ = kin::compute_moved(kinematics_, q_kin, kin_data_);
}

void GazeController::stabilize(const HeadState& head) noexcept {
  est::EstimatorInputs in;
  in.q = q_;
  for (int i = 0; i < kNumTorsoJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool fresh =
        head.t_ns - head.joints.torso_cmd_stamp_ns[k] <= params_.torso_command_timeout_ns;
    in.q_T_dot_commanded(i) = fresh ? head.joints.torso_cmd_deg_s[k] * kDeg : 0.0;
    in.q_T_ddot_ramp(i) = head.joints.torso_cmd_accel_deg_s2[k] * kDeg;
  }
  in.q_N_dot_commanded = head.neck_sent_rad_s;  // what the boards execute now (fused internal model)
  std::int64_t q_N_stamp_ns = head.t_ns;
  for (int i = index(Joint::neck_pitch); i <= index(Joint::neck_yaw); ++i) {
    q_N_stamp_ns = std::min(q_N_stamp_ns, head.joints.q_stamp_ns[static_cast<std::size_t>(i)]);
  }
  in.q_N_age_s = static_cast<double>(head.t_ns - q_N_stamp_ns) * 1e-9;
  double age_sum_s = 0.0;
  for (int i = 0; i <= index(Joint::neck_yaw); ++i) {
    age_sum_s += static_cast<double>(head.t_ns - head.joints.q_stamp_ns[static_cast<std::size_t>(i)]) * 1e-9;
  }
  in.q_TN_age_s = age_sum_s / (index(Joint::neck_yaw) + 1);
  in.w_S = head.w_S;
  in.w_S_age_s = static_cast<double>(head.t_ns - head.w_S_stamp_ns) * 1e-9;
  in.gyro_new = head.new_gyro_samples > 0;
  in.commanded_motion = !in.q_T_dot_commanded.isZero() || !command_.q_N_dot.isZero() ||
                        !command_.q_E_dot.isZero();
  const auto& x_fp_dot = estimator_.update(kin_data_, kin_status_, in, dt_);
  stabilizer_.update(kin_data_, kin_status_, q_, x_fp_dot, dt_, command_);
}

void GazeController::fill_report(const HeadState& head, bool commands_sent) noexcept {
  report_.cycle = cycle_index_;
  report_.t_ns = head.t_ns;
  report_.phase = phase_;
  report_.safe = safe_;
  report_.source = estimator_.status().active;
  report_.configured = estimator_.status().configured;
  report_.kin = kin_status_;
  report_.stab = command_.status;
  report_.commands_sent = commands_sent;
  const auto& x_fp_dot = estimator_.x_fp_dot();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    report_.x_fp[k] = static_cast<float>(kin_data_.x_fp(i));
    report_.x_fp_dot[k] = static_cast<float>(x_fp_dot.v(i));
    report_.x_fp_dot[k + 3] = static_cast<float>(x_fp_dot.w(i));
    report_.cmd_deg_s[k] = static_cast<float>(command_.q_N_dot(i) / kDeg);
    report_.cmd_deg_s[k + 3] = static_cast<float>(command_.q_E_dot(i) / kDeg);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    report_.q_deg[static_cast<std::size_t>(i)] =
        static_cast<float>(head.joints.q_deg[static_cast<std::size_t>(i)]);
  }
  report_.can_frames = head.can_frames;
  report_.imu_samples = head.new_gyro_samples;
  report_.guard = estimator_.status().guard;
  if (const std::uint32_t changes = io_.board_changes(); changes != reported_board_changes_) {
    reported_board_changes_ = changes;
    for (int i = 0; i < kNumHeadJoints; ++i) report_.boards[static_cast<std::size_t>(i)] = report_of(io_.board(i));
  }
  report_.foreign = head.joints.foreign;
  report_.foreign_active = head.foreign;
  report_.sensors = head.sensors;
  report_.implausible = head.implausible;
}

}  // namespace gazestab::loop
