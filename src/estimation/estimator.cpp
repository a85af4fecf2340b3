#include "estimation/estimator.hpp"

#include "common/finite.hpp"

namespace gazestab::est {

namespace {

bool reads_gyro(Source source) noexcept { return source == Source::ifb || source == Source::fused; }

/// The guard is off where no residual is ever fed back (kFF, the paper's iFB on the raw gyro).
StabilityGuardParams guard_params(const EstimatorParams& p) noexcept {
  StabilityGuardParams g = p.guard;
  g.enabled = g.enabled && (p.source == Source::fused ||
                            (p.source == Source::ifb && p.ifb_own_motion_model));
  return g;
}

}  // namespace

const char* to_string(Source source) noexcept {
  const auto i = static_cast<std::size_t>(source);
  return i < kSourceNames.size() ? kSourceNames[i].data() : "unknown";
}

Estimator::Estimator(const EstimatorParams& params) noexcept
    : params_(params),
      torso_diff_(params.torso_differentiator),
      bias_(params.bias),
      model_(params.model),
      guard_(guard_params(params)),
      adaptation_(params.adaptation, {params.model.neck_gain, params.model.neck_natural_period_s,
                                      params.model.neck_damping, params.model.neck_dead_time_s}),
      latency_(params.latency, params.model.sensing_latency_s) {
  reset();
}

void Estimator::apply_residual_filters(Source source) noexcept {
  const EstimatorParams::ResidualFilters* f = source == Source::ifb     ? &params_.ifb_filters
                                              : source == Source::fused ? &params_.fused_filters
                                                                        : nullptr;
  const double cutoff = f != nullptr ? f->cutoff_hz : std::numeric_limits<double>::quiet_NaN();
  const double tau = f != nullptr ? f->rate_time_constant_s : std::numeric_limits<double>::quiet_NaN();
  model_.set_residual_filters(std::isfinite(cutoff) ? cutoff : params_.model.residual_cutoff_hz,
                              std::isfinite(tau) ? tau : params_.model.rate_time_constant_s);
}

void Estimator::reset() noexcept {
  apply_residual_filters(params_.source);
  adaptation_.restart();
  model_.set_neck_response(adaptation_.response());
  latency_.restart();
  if (params_.latency.enabled) model_.set_sensing_latency(latency_.latency_s());
  reset_motion();
  bias_.reset();
  guard_.reset();
  guard_.set_model_latency(model_.params().sensing_latency_s, latency_.settled());
  model_.set_horizon_scale(guard_.status().horizon_scale);
  status_ = EstimatorStatus{};
  status_.configured = params_.source;
  status_.active = params_.source;
  status_.bias = bias_.status();
  status_.guard = guard_.status();
}

void Estimator::reset_motion() noexcept {
  torso_diff_.reset();
  model_.reset();
  adaptation_.reset();
  latency_.reset();
  guard_.clear_history();
  x_fp_dot_.set_zero();
  q_T_dot_.setZero();
}

void Estimator::set_source(Source source) noexcept {
  params_.source = source;
  apply_residual_filters(source);
  guard_ = StabilityGuard(guard_params(params_));
  guard_.set_model_latency(model_.params().sensing_latency_s, latency_.settled());
  model_.set_horizon_scale(guard_.status().horizon_scale);
  reset_motion();
  status_.configured = source;
  status_.active = source;
  status_.fallback = false;
  status_.guard = guard_.status();
}

BiasStatus Estimator::calibrate_bias(const Eigen::Vector3d& w_S, double dt) noexcept {
  status_.bias = bias_.calibrate(w_S, dt);
  return status_.bias;
}

bool Estimator::model_feeds_forward() const noexcept {
  switch (params_.source) {
    case Source::kff:
      // The model's torso input is a command: differentiated encoders go through J_TN as they are.
      return params_.kff_own_motion_model &&
             params_.torso_velocity == TorsoVelocitySource::commanded;
    case Source::fused: return true;
    case Source::ifb:
    case Source::none: return false;
  }
  return false;
}

bool Estimator::reads_model(Source active) const noexcept {
  switch (active) {
    case Source::kff: return model_feeds_forward();
    case Source::ifb: return params_.ifb_own_motion_model;
    case Source::fused: return true;
    case Source::none: return false;
  }
  return false;
}

void Estimator::update_torso_velocity(const EstimatorInputs& inputs, double dt) noexcept {
  // The differentiator runs every cycle whatever the source, so a later switch finds it settled.
  const Eigen::Vector3d q_T = inputs.q.head<3>();
  torso_diff_.update(q_T, dt);
  q_T_dot_ = params_.torso_velocity == TorsoVelocitySource::commanded ? inputs.q_T_dot_commanded
                                                                      : torso_diff_.q_dot();
  if (!all_finite(q_T_dot_)) q_T_dot_.setZero();
}

void Estimator::adapt_model(const kin::HeadKinematicsData& data, const EstimatorInputs& inputs,
                            bool gyro_ok, const Eigen::Vector3d& w_S, double dt) noexcept {
  if (params_.adaptation.enabled &&
      adaptation_.update(inputs.q.segment<3>(index(Joint::neck_pitch)), inputs.q_N_age_s,
                         inputs.q_N_dot_commanded, dt)) {
    model_.set_neck_response(adaptation_.response());
  }
  if (!params_.latency.enabled) return;
  Eigen::Vector3d g;
  g.noalias() = data.R_root_imu * w_S;
  if (latency_.update(data.J_TN.bottomRows<3>(), inputs.q.head<6>(), inputs.q_TN_age_s, g,
                      gyro_ok && inputs.gyro_new, inputs.w_S_age_s, dt)) {
    model_.set_sensing_latency(latency_.latency_s());
    guard_.set_model_latency(latency_.latency_s(), latency_.settled());
    model_.set_horizon_scale(guard_.status().horizon_scale);
    status_.guard = guard_.status();
  }
}

bool Estimator::update_gyro(const EstimatorInputs& inputs, double dt,
                            Eigen::Vector3d& w_S) noexcept {
  const bool imu_ok = !status_.imu_stale && bias_.status() == BiasStatus::calibrated &&
                      all_finite(inputs.w_S);
  w_S.setZero();
  if (imu_ok) {
    if (inputs.gyro_new) bias_.track(inputs.w_S, inputs.commanded_motion, dt);
    w_S = inputs.w_S - bias_.bias();
    apply_deadband(w_S, params_.gyro_deadband_rad_s);
  }
  status_.bias = bias_.status();
  return imu_ok;
}

Source Estimator::select_source(bool imu_ok) noexcept {
  Source active = params_.source;
  if (reads_gyro(params_.source) && !imu_ok) {
    active = params_.imu_fallback == ImuFallback::kff ? Source::kff : Source::none;
  }
  const bool fallback = active != params_.source;
  if (fallback != status_.fallback) ++status_.fallback_changes;
  status_.fallback = fallback;
  status_.active = active;
  return active;
}

void Estimator::write_without_model(Source active, const kin::HeadKinematicsData& data,
                                    kin::KinStatus kin_status,
                                    const Eigen::Vector3d& w_S) noexcept {
  switch (active) {
    case Source::kff: kff_velocity(data, q_T_dot_, x_fp_dot_); return;
    case Source::ifb: ifb_velocity(data, kin_status, w_S, x_fp_dot_); return;
    case Source::fused:  // always through the model
    case Source::none:
      x_fp_dot_.set_zero();
      x_fp_dot_.includes_own_neck_motion = false;
      return;
  }
}

const FixationVelocity& Estimator::update(const kin::HeadKinematicsData& data,
                                          kin::KinStatus kin_status,
                                          const EstimatorInputs& inputs, double dt) noexcept {
  update_torso_velocity(inputs, dt);
  Eigen::Vector3d w_S;
  const bool gyro_ok = update_gyro(inputs, dt, w_S);
  // The guard's last resort takes the gyro sources out as a stale IMU would.
  const Source active = select_source(gyro_ok && status_.guard.state != GuardState::open_loop);

  // The internal model steps once per cycle whatever the source and whether it is read, so it
  // stays aligned with the commands in flight; the sources below read its estimate. Without
  // feed-forward (iFB) it sees no torso; only the gyro sources observe its residual.
  Eigen::Vector3d model_torso = Eigen::Vector3d::Zero();
  if (model_feeds_forward()) model_torso = q_T_dot_;
  model_.step(model_torso, inputs.q_N_dot_commanded, dt, inputs.q_T_ddot_ramp);
  adapt_model(data, inputs, gyro_ok && kin_status != kin::KinStatus::non_finite_joints, w_S, dt);
  const bool kinematics_ok = kin_status != kin::KinStatus::non_finite_joints;
  const bool from_model = kinematics_ok && reads_model(active);
  if (from_model && reads_gyro(active)) {
    model_.observe(data, w_S, inputs.gyro_new, dt);
    // The residual is fed back: the only path a wrong model can turn into a limit cycle.
    model_.set_horizon_scale(guard_.update(inputs.q_N_dot_commanded, dt));
    status_.guard = guard_.status();
  } else {
    model_.clear_residual();
  }

  if (from_model) {
    model_.estimate(data, kin_status, x_fp_dot_);
  } else {
    write_without_model(kinematics_ok ? active : Source::none, data, kin_status, w_S);
  }
  if (!x_fp_dot_.all_finite()) x_fp_dot_.set_zero();
  x_fp_dot_.neck_gain = model_.params().neck_gain;  // adapted online when model_adaptation
  x_fp_dot_.eye_gain = model_.params().eye_gain;
  return x_fp_dot_;
}

}  // namespace gazestab::est
