#include "estimation/estimator.hpp"

namespace gazestab::est {

const char* to_string(Source source) noexcept {
  const auto i = static_cast<std::size_t>(source);
  return i < kSourceNames.size() ? kSourceNames[i].data() : "unknown";
}

Estimator::Estimator(const EstimatorParams& params) noexcept
    : params_(params),
      torso_diff_(params.torso_differentiator),
      bias_(params.bias),
      model_(params.model) {
  reset();
}

void Estimator::reset() noexcept {
  reset_motion();
  bias_.reset();
  status_ = EstimatorStatus{};
  status_.configured = params_.source;
  status_.active = params_.source;
  status_.bias = bias_.status();
}

void Estimator::reset_motion() noexcept {
  torso_diff_.reset();
  model_.reset();
  x_fp_dot_.set_zero();
  q_T_dot_.setZero();
}

bool Estimator::uses_model() const noexcept {
  switch (params_.source) {
    case Source::kff:
      // The model's torso input is a command: differentiated encoders go through J_TN as they are.
      return params_.kff_own_motion_model &&
             params_.torso_velocity == TorsoVelocitySource::commanded;
    case Source::ifb: return params_.ifb_own_motion_model;
    case Source::fused: return true;
    case Source::none: return false;
  }
  return false;
}

BiasStatus Estimator::calibrate_bias(const Eigen::Vector3d& w_S, double dt) noexcept {
  status_.bias = bias_.calibrate(w_S, dt);
  return status_.bias;
}

const FixationVelocity& Estimator::update(const kin::HeadKinematicsData& data,
                                          kin::KinStatus kin_status,
                                          const EstimatorInputs& inputs, double dt) noexcept {
  // The differentiator runs every cycle whatever the source, so a later switch finds it settled.
  const Eigen::Vector3d q_T = inputs.q.head<3>();
  torso_diff_.update(q_T, dt);
  q_T_dot_ = params_.torso_velocity == TorsoVelocitySource::commanded ? inputs.q_T_dot_commanded
                                                                      : torso_diff_.q_dot();
  if (!q_T_dot_.allFinite()) q_T_dot_.setZero();

  const bool needs_imu = params_.source == Source::ifb || params_.source == Source::fused;
  const bool imu_ok = !status_.imu_stale && bias_.status() == BiasStatus::calibrated &&
                      inputs.w_S.allFinite();
  Eigen::Vector3d w_S = Eigen::Vector3d::Zero();
  if (imu_ok) {
    if (inputs.gyro_new) bias_.track(inputs.w_S, inputs.commanded_motion, dt);
    w_S = inputs.w_S - bias_.bias();
    apply_deadband(w_S, params_.gyro_deadband_rad_s);
  }
  status_.bias = bias_.status();

  Source active = params_.source;
  if (needs_imu && !imu_ok) active = params_.imu_fallback == ImuFallback::kff ? Source::kff : Source::none;
  const bool fallback = active != params_.source;
  if (fallback != status_.fallback) ++status_.fallback_changes;
  status_.fallback = fallback;
  status_.active = active;

  // The internal model steps exactly once per cycle, whatever produces the output, so it stays
  // aligned with the commands in flight. iFB has no feed-forward: its model sees no torso.
  const bool model = uses_model();
  const bool model_predicts_kff = model && params_.source != Source::ifb;
  Eigen::Vector3d model_torso = Eigen::Vector3d::Zero();
  if (model_predicts_kff) model_torso = q_T_dot_;
  const Eigen::Vector3d& q_N_cmd = inputs.q_N_dot_commanded;
  if (kin_status == kin::KinStatus::non_finite_joints) {
    if (model) model_.advance(model_torso, q_N_cmd, dt);
    x_fp_dot_.set_zero();
    x_fp_dot_.includes_own_neck_motion = false;
    return x_fp_dot_;
  }
  switch (active) {
    case Source::none:
      if (model) model_.advance(model_torso, q_N_cmd, dt);
      x_fp_dot_.set_zero();
      x_fp_dot_.includes_own_neck_motion = false;
      break;
    case Source::kff:
      if (model_predicts_kff) {
        model_.predict_only(data, q_T_dot_, q_N_cmd, dt, x_fp_dot_);
      } else {
        if (model) model_.advance(model_torso, q_N_cmd, dt);
        kff_velocity(data, q_T_dot_, x_fp_dot_);
      }
      break;
    case Source::ifb:
      if (model) {
        model_.update(data, kin_status, model_torso, q_N_cmd, w_S, dt, x_fp_dot_);
      } else {
        ifb_velocity(data, kin_status, w_S, x_fp_dot_);
      }
      break;
    case Source::fused:
      model_.update(data, kin_status, q_T_dot_, q_N_cmd, w_S, dt, x_fp_dot_);
      break;
  }
  if (!x_fp_dot_.all_finite()) x_fp_dot_.set_zero();
  return x_fp_dot_;
}

}  // namespace gazestab::est
