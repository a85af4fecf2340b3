#include "loop/controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gazestab::loop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kImuReadChunk = 256;
constexpr int kMaxImuReadsPerCycle = 16;

bool needs_imu(est::Source source) {
  return source == est::Source::ifb || source == est::Source::fused;
}

Joint head_joint(int i) { return static_cast<Joint>(kNumTorsoJoints + i); }

}  // namespace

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
    case SafeReason::board_not_in_velocity: return "a head board is not in velocity mode";
    case SafeReason::board_fault: return "a head board reports a fault";
    case SafeReason::bus_off: return "CAN bus-off";
    case SafeReason::non_finite: return "non-finite command";
    case SafeReason::imu_config_failed: return "IMU configuration failed";
  }
  return "?";
}

GazeController::GazeController(const RobotDescription& robot, const ControllerParams& params)
    : robot_(robot),
      params_(params),
      dt_(1.0 / params.rate_hz),
      map_(robot),
      imu_(xsens::mtdata_layout(params.imu.output_mode, params.imu.output_settings)),
      imu_config_(params.imu),
      estimator_(params.estimation),
      stabilizer_(robot, params.stabilization) {
  // kFF needs no IMU: a missing or silent MTx must not keep it from starting.
  if (!params_.configure_imu || !needs_imu(params_.estimation.source)) {
    phase_ = Phase::waiting_for_sensors;
  }
}

int GazeController::enable_frames(std::array<hal::CanFrame, 4 * kNumHeadJoints>& out) const {
  int n = 0;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto& can = map_.can(head_joint(i));
    const auto axis = icub_can::axis_address(can);
    out[static_cast<std::size_t>(n++)] = icub_can::encode_get_firmware_version(axis);
    out[static_cast<std::size_t>(n++)] = icub_can::encode_set_vel_shift(axis, can.vel_shift);
    out[static_cast<std::size_t>(n++)] = icub_can::encode_set_vel_timeout(
        axis, static_cast<std::int16_t>(params_.board_velocity_timeout_ms));
    out[static_cast<std::size_t>(n++)] =
        icub_can::encode_set_control_mode(axis, icub_can::ControlMode::velocity);
  }
  return n;
}

int GazeController::disable_frames(std::array<hal::CanFrame, 2 * kNumHeadJoints>& out) const {
  int n = 0;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto& can = map_.can(head_joint(i));
    out[static_cast<std::size_t>(n++)] = icub_can::velocity_move(can, 0.0);
    out[static_cast<std::size_t>(n++)] = icub_can::encode_set_control_mode(
        icub_can::axis_address(can), icub_can::ControlMode::position);
  }
  return n;
}

const CycleReport& GazeController::cycle(Transport& transport, std::int64_t now_ns) noexcept {
  drain(transport, now_ns);
  update_kinematics();
  advance_phase(transport, now_ns);
  safe_ = check_safety(transport, now_ns);
  if (safe_ == SafeReason::board_not_in_velocity) query_modes(transport, now_ns);
  if (safe_ == SafeReason::none) {
    stabilize(now_ns);
  } else {
    command_ = stab::StabilizerCommand{};
    stabilizer_.reset();
    estimator_.reset_motion();
    ++counters_.safe_cycles;
  }
  send_commands(transport);
  fill_report(now_ns);
  ++cycle_index_;
  return report_;
}

void GazeController::drain(Transport& transport, std::int64_t now_ns) noexcept {
  cycle_frames_ = 0;
  hal::CanFrame frame;
  for (int i = 0; i < kMaxFramesPerCycle; ++i) {
    const auto result = transport.can_receive(frame);
    if (result == hal::IoResult::error) ++counters_.can_rx_errors;
    if (result != hal::IoResult::ok) break;
    apply_frame(map_, frame, now_ns, feedback_);
    ++cycle_frames_;
  }
  std::array<std::uint8_t, kImuReadChunk> bytes{};
  auto to_configurator = [this](const xsens::MtMessage& m) {
    if (imu_config_.in_progress()) imu_config_.on_message(m);
  };
  for (int i = 0; i < kMaxImuReadsPerCycle; ++i) {
    const std::ptrdiff_t n = transport.imu_read(bytes);
    if (n < 0) ++counters_.imu_read_errors;
    if (n <= 0) break;
    imu_.feed(std::span(bytes.data(), static_cast<std::size_t>(n)), now_ns, to_configurator);
  }
  cycle_imu_samples_ = imu_.take_new_samples();
  estimator_.set_imu_stale(!imu_.fresh(now_ns, params_.imu_timeout_ns));
}

void GazeController::advance_phase(Transport& transport, std::int64_t now_ns) noexcept {
  const bool imu_needed = needs_imu(params_.estimation.source);
  switch (phase_) {
    case Phase::configuring_imu: {
      if (!imu_config_.in_progress() && !imu_config_.done() && !imu_config_.failed()) {
        imu_config_.start();
      }
      const auto request = imu_config_.poll(now_ns);
      if (!request.empty()) transport.imu_write(request);
      if (imu_config_.done()) phase_ = Phase::waiting_for_sensors;
      break;
    }
    case Phase::waiting_for_sensors:
      if (positions_fresh(feedback_, now_ns, params_.encoder_timeout_ns) &&
          (!imu_needed || imu_.fresh(now_ns, params_.imu_timeout_ns))) {
        phase_ = imu_needed ? Phase::calibrating : Phase::running;
      }
      break;
    case Phase::calibrating:
      if (cycle_imu_samples_ > 0 &&
          estimator_.calibrate_bias(imu_.w_S(), imu_period_s()) == est::BiasStatus::calibrated) {
        phase_ = Phase::running;
      }
      break;
    case Phase::running:
      break;
  }
}

SafeReason GazeController::check_safety(const Transport& transport,
                                        std::int64_t now_ns) const noexcept {
  if (imu_config_.failed()) return SafeReason::imu_config_failed;
  if (phase_ != Phase::running) return SafeReason::starting;
  if (transport.can_status().bus_off) return SafeReason::bus_off;
  if (!positions_fresh(feedback_, now_ns, params_.encoder_timeout_ns)) {
    return SafeReason::stale_encoders;
  }
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto j = static_cast<std::size_t>(index(head_joint(i)));
    const auto mode = feedback_.mode[j];
    if (feedback_.fault[j] != 0 || mode == static_cast<std::uint8_t>(icub_can::ControlMode::hwFault)) {
      return SafeReason::board_fault;
    }
    if (!feedback_.status_seen[j] ||
        mode != static_cast<std::uint8_t>(icub_can::ControlMode::velocity)) {
      return SafeReason::board_not_in_velocity;
    }
  }
  if (kin_status_ == kin::KinStatus::non_finite_joints) return SafeReason::non_finite;
  return SafeReason::none;
}

void GazeController::query_modes(Transport& transport, std::int64_t now_ns) noexcept {
  if (now_ns < next_mode_query_ns_) return;
  next_mode_query_ns_ = now_ns + kModeQueryPeriodNs;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const Joint j = head_joint(i);
    if (feedback_.mode[static_cast<std::size_t>(index(j))] ==
        static_cast<std::uint8_t>(icub_can::ControlMode::velocity)) {
      continue;
    }
    if (transport.can_send(icub_can::encode_get_control_mode(map_.address_of(j))) !=
        hal::IoResult::ok) {
      ++counters_.can_tx_refused;
    }
  }
}

void GazeController::update_kinematics() noexcept {
  for (int i = 0; i < kNumJoints; ++i) q_(i) = feedback_.q_deg[static_cast<std::size_t>(i)] * kDeg;
  kin::JointVector q_kin = q_;
  auto& vergence = q_kin(index(Joint::eyes_vergence));
  vergence = std::max(vergence, params_.kinematics_vergence_min_rad);
  kin_status_ = kin::compute(robot_, q_kin, kin_data_);
}

void GazeController::stabilize(std::int64_t now_ns) noexcept {
  est::EstimatorInputs in;
  in.q = q_;
  for (int i = 0; i < kNumTorsoJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool fresh = now_ns - feedback_.torso_cmd_stamp_ns[k] <= params_.torso_command_timeout_ns;
    in.q_T_dot_commanded(i) = fresh ? feedback_.torso_cmd_deg_s[k] * kDeg : 0.0;
  }
  in.q_N_dot_commanded = sent_q_N_dot_;  // what the boards execute now (fused internal model)
  in.w_S = imu_.w_S();
  in.gyro_new = cycle_imu_samples_ > 0;
  in.commanded_motion = !in.q_T_dot_commanded.isZero() || !command_.q_N_dot.isZero() ||
                        !command_.q_E_dot.isZero();
  const auto& x_fp_dot = estimator_.update(kin_data_, kin_status_, in, dt_);
  stabilizer_.update(kin_data_, kin_status_, q_, x_fp_dot, dt_, command_);
  if (!command_.q_N_dot.allFinite() || !command_.q_E_dot.allFinite()) {
    command_ = stab::StabilizerCommand{};
    safe_ = SafeReason::non_finite;
  }
}

void GazeController::send_commands(Transport& transport) noexcept {
  const bool due = cycle_index_ % static_cast<std::uint64_t>(params_.command_divider) == 0;
  report_.commands_sent = due;
  if (!due) return;
  sent_q_N_dot_ = command_.q_N_dot;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const double rad_s = i < 3 ? command_.q_N_dot(i) : command_.q_E_dot(i - 3);
    const auto frame = icub_can::velocity_move(map_.can(head_joint(i)), rad_s / kDeg,
                                               params_.command_accel_deg_s2);
    if (transport.can_send(frame) != hal::IoResult::ok) ++counters_.can_tx_refused;
  }
}

void GazeController::fill_report(std::int64_t now_ns) noexcept {
  report_.cycle = cycle_index_;
  report_.t_ns = now_ns;
  report_.phase = phase_;
  report_.safe = safe_;
  report_.source = estimator_.status().active;
  report_.kin = kin_status_;
  report_.stab = command_.status;
  const auto& x_fp_dot = estimator_.x_fp_dot();
  for (int i = 0; i < 3; ++i) {
    report_.x_fp[static_cast<std::size_t>(i)] = static_cast<float>(kin_data_.x_fp(i));
    report_.x_fp_dot[static_cast<std::size_t>(i)] = static_cast<float>(x_fp_dot.v(i));
    report_.x_fp_dot[static_cast<std::size_t>(i + 3)] = static_cast<float>(x_fp_dot.w(i));
    report_.cmd_deg_s[static_cast<std::size_t>(i)] = static_cast<float>(command_.q_N_dot(i) / kDeg);
    report_.cmd_deg_s[static_cast<std::size_t>(i + 3)] =
        static_cast<float>(command_.q_E_dot(i) / kDeg);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    report_.q_deg[static_cast<std::size_t>(i)] =
        static_cast<float>(feedback_.q_deg[static_cast<std::size_t>(i)]);
  }
  report_.can_frames = cycle_frames_;
  report_.imu_samples = cycle_imu_samples_;
}

}  // namespace gazestab::loop
