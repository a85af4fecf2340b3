#include "estimation/internal_model.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/lti.hpp"
#include "estimation/kff.hpp"

namespace gazestab::est {
namespace {

double finite_or(double x, double fallback) noexcept { return std::isfinite(x) ? x : fallback; }

}  // namespace

// ---- JointResponseModel -----------------------------------------------------------------------

JointResponseModel JointResponseModel::second_order(double gain, double natural_period_s,
                                                    double damping, double delay_s) noexcept {
  JointResponseModel m;
  m.set_second_order(gain, natural_period_s, damping, delay_s);
  m.reset();
  return m;
}

void DelaySensitivity::discretize(const Eigen::Matrix2d& A, const Eigen::Vector2d& B,
                                  const Eigen::Matrix2d& Phi, const Eigen::Matrix2d& Phi_rest) noexcept {
  Phi_ = Phi;
  delayed_B_.noalias() = Phi_rest * B;
  B_ = B;
  A_inv_row0_ = A.inverse().row(0);  // det = 1/Tw^2 > 0
}

Eigen::Vector3d DelaySensitivity::step(const JointResponseModel& model) noexcept {
  const Eigen::RowVector3d du = (model.delayed_input(2) - model.delayed_input(1)).transpose();
  const Eigen::Matrix<double, 2, 3> S_prev = S_;
  S_.noalias() = Phi_ * S_prev;
  S_.noalias() += delayed_B_ * du;
  return (A_inv_row0_ * (S_ - S_prev - B_ * du)).transpose();
}

JointResponseModel JointResponseModel::first_order(double gain, double time_constant_s,
                                                   double delay_s) noexcept {
  JointResponseModel m;
  const double tau = std::max(finite_or(time_constant_s, 0.0), 1e-4);
  lti::first_order(finite_or(gain, 1.0), tau, m.A_, m.B_);
  m.A_inv_ = m.A_.inverse();
  m.delay_s_ = std::max(finite_or(delay_s, 0.0), 0.0);
  m.reset();
  return m;
}

void JointResponseModel::set_second_order(double gain, double natural_period_s, double damping,
                                          double delay_s) noexcept {
  const double Tw = std::max(finite_or(natural_period_s, 1e-4), 1e-4);
  const double zeta = std::max(finite_or(damping, 1.0), 1e-3);
  lti::second_order(finite_or(gain, 1.0), Tw, zeta, A_, B_);
  A_inv_ = A_.inverse();  // det = 1/Tw^2 > 0
  delay_s_ = std::max(finite_or(delay_s, 0.0), 0.0);
  dt_ = 0.0;  // rediscretise at the next step
}

void JointResponseModel::set_delay(double delay_s) noexcept {
  delay_s_ = std::max(finite_or(delay_s, 0.0), 0.0);
  dt_ = 0.0;  // rediscretise at the next step
}

void JointResponseModel::set_input_age_cycles(int cycles) noexcept {
  input_age_cycles_ = std::max(cycles, 0);
  dt_ = 0.0;  // rediscretise
}

void JointResponseModel::reset() noexcept {
  x_.setZero();
  x_prev_.setZero();
  y_.setZero();
  last_dt_ = 0.0;
  for (Eigen::Vector3d& u : u_) u.setZero();
  head_ = 0;
}

void JointResponseModel::discretize(double dt) noexcept {
  const double max_delay = static_cast<double>(kMaxInputs - 3) * dt;
  const double D =
      std::clamp(delay_s_ - static_cast<double>(input_age_cycles_) * dt, 0.0, max_delay);
  n_ = static_cast<int>(std::floor(D / dt + 1e-9));
  f_ = D - static_cast<double>(n_) * dt;
  if (f_ < 1e-12 * dt) f_ = 0.0;
  if (f_ > 0.0) {
    // Two exponentials, not three: Phi = e^{A (dt-f)} e^{A f}.
    Eigen::Matrix2d Phi_rest, Phi_f;
    Eigen::Vector2d Gamma_f;
    lti::zoh_discretize_2x2(A_, A_inv_, B_, dt - f_, Phi_rest, Gamma0_);
    lti::zoh_discretize_2x2(A_, A_inv_, B_, f_, Phi_f, Gamma_f);
    Phi_.noalias() = Phi_rest * Phi_f;
    Gamma1_.noalias() = Phi_rest * Gamma_f;
  } else {
    lti::zoh_discretize_2x2(A_, A_inv_, B_, dt, Phi_, Gamma0_);
    Gamma1_.setZero();
  }
  dt_ = dt;
}

const Eigen::Vector3d& JointResponseModel::step(const Eigen::Vector3d& u, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return y_;
  if (dt != dt_) discretize(dt);
  head_ = (head_ + 1) & (kMaxInputs - 1);
  Eigen::Vector3d& newest = u_[static_cast<std::size_t>(head_)];
  for (int i = 0; i < 3; ++i) newest(i) = std::isfinite(u(i)) ? u(i) : 0.0;
  const Eigen::Vector3d& u_old = delayed_input(2);
  const Eigen::Vector3d& u_new = delayed_input(1);
  x_prev_ = x_;
  x_ = (Phi_ * x_ + Gamma1_ * u_old.transpose() + Gamma0_ * u_new.transpose()).eval();
  y_ = x_.row(0).transpose();
  last_dt_ = dt;
  return y_;
}

Eigen::Vector3d JointResponseModel::displacement() const noexcept {
  const Eigen::Vector3d u_integral = f_ * delayed_input(2) + (last_dt_ - f_) * delayed_input(1);
  return (A_inv_.row(0) * (x_ - x_prev_ - B_ * u_integral.transpose())).transpose();
}

// ---- InternalModelEstimator -------------------------------------------------------------------

InternalModelEstimator::InternalModelEstimator(const InternalModelParams& params) noexcept
    : params_(params),
      torso_(JointResponseModel::first_order(1.0, params.torso_time_constant_s,
                                             params.sensing_latency_s)),
      torso_now_(JointResponseModel::first_order(1.0, params.torso_time_constant_s, 0.0)) {
  set_neck_response({params.neck_gain, params.neck_natural_period_s, params.neck_damping,
                     params.neck_dead_time_s});
  torso_decay_eyes_ = torso_decay(params_.eye_latency_s());
  // The neck command the loop hands over is the previous cycle's: already a cycle on the bus.
  neck_.set_input_age_cycles(1);
  neck_at_eyes_.set_input_age_cycles(1);
  reset();
}

void InternalModelEstimator::set_neck_response(const SecondOrderResponse& neck) noexcept {
  params_.neck_gain = neck.gain;
  params_.neck_natural_period_s = neck.natural_period_s;
  params_.neck_damping = neck.damping;
  params_.neck_dead_time_s = neck.dead_time_s;
  neck_.set_second_order(neck.gain, neck.natural_period_s, neck.damping,
                         params_.sensing_latency_s + neck.dead_time_s);
  neck_at_eyes_.set_second_order(neck.gain, neck.natural_period_s, neck.damping,
                                 std::max(neck.dead_time_s - params_.eye_latency_s(), 0.0));
  torso_decay_neck_ = torso_decay(params_.neck_latency_s());
}

void InternalModelEstimator::set_sensing_latency(double latency_s) noexcept {
  params_.sensing_latency_s = std::max(finite_or(latency_s, params_.sensing_latency_s), 0.0);
  torso_.set_delay(params_.sensing_latency_s);
  neck_.set_delay(params_.sensing_latency_s + params_.neck_dead_time_s);
}

void InternalModelEstimator::reset() noexcept {
  torso_.reset();
  torso_now_.reset();
  neck_.reset();
  neck_at_eyes_.reset();
  q_T_dot_.setZero();
  q_T_ddot_ramp_.setZero();
  torso_reference_now_.setZero();
  torso_reference_.setZero();
  clear_residual();
}

void InternalModelEstimator::clear_residual() noexcept {
  w_res_.setZero();
  w_res_prev_.setZero();
  w_res_rate_.setZero();
  w_res_curvature_.setZero();
  residual_started_ = false;
  since_observation_s_ = 0.0;
  past_count_ = 0;
  linear_error_ = curved_error_ = 0.0;
}

void InternalModelEstimator::set_horizon_scale(double scale) noexcept {
  horizon_scale_ = std::isfinite(scale) ? std::clamp(scale, 0.0, 1.0) : 0.0;
}

void InternalModelEstimator::set_residual_filters(double cutoff_hz, double rate_time_constant_s) noexcept {
  params_.residual_cutoff_hz = finite_or(cutoff_hz, params_.residual_cutoff_hz);
  if (rate_time_constant_s > 0.0 && std::isfinite(rate_time_constant_s)) params_.rate_time_constant_s = rate_time_constant_s;
  residual_alpha_ = PerPeriod{};  // its step factor depends on the corner
}

void InternalModelEstimator::step(const Eigen::Vector3d& q_T_dot,
                                  const Eigen::Vector3d& q_N_dot_commanded, double dt,
                                  const Eigen::Vector3d& q_T_ddot_ramp) noexcept {
  q_T_dot_ = q_T_dot;
  for (int i = 0; i < 3; ++i) q_T_ddot_ramp_(i) = std::isfinite(q_T_ddot_ramp(i)) ? std::max(q_T_ddot_ramp(i), 0.0) : 0.0;
  const Eigen::Vector3d r_T = advance_torso_reference(dt);
  torso_.step(r_T, dt);
  torso_now_.step(r_T, dt);
  neck_.step(q_N_dot_commanded, dt);
  neck_at_eyes_.step(q_N_dot_commanded, dt);
}

void InternalModelEstimator::observe(const kin::HeadKinematicsData& data,
                                     const Eigen::Vector3d& w_S, bool gyro_new, double dt) noexcept {
  since_observation_s_ += dt;
  if (!gyro_new) return;
  Eigen::Vector3d w_hat;  // the rotation our commands predict the gyro sees
  w_hat.noalias() = data.J_TN.bottomLeftCorner<3, 3>() * torso_.velocity();
  w_hat += neck_rotation(data, neck_.velocity());
  Eigen::Vector3d raw;
  raw.noalias() = data.R_root_imu * w_S;
  raw -= w_hat;
  filter_residual(raw, since_observation_s_);
  since_observation_s_ = 0.0;
}

void InternalModelEstimator::filter_residual(const Eigen::Vector3d& raw, double dt) noexcept {
  const bool dt_ok = dt > 0.0 && std::isfinite(dt);
  double alpha = 1.0;
  if (params_.residual_cutoff_hz > 0.0 && dt_ok) {
    alpha = residual_alpha_(dt, [this](double h) {
      return -std::expm1(-2.0 * std::numbers::pi * params_.residual_cutoff_hz * h);
    });
  }
  w_res_ += alpha * (raw - w_res_);
  if (!w_res_.allFinite()) {
    clear_residual();
    return;
  }
  if (params_.latency_compensation && dt_ok) {
    if (residual_started_) {
      const double beta = dt / (params_.rate_time_constant_s + dt);
      const Eigen::Vector3d rate_prev = w_res_rate_;
      w_res_rate_ += beta * ((w_res_ - w_res_prev_) / dt - w_res_rate_);
      if (params_.residual_curvature) {
        w_res_curvature_ += beta * ((w_res_rate_ - rate_prev) / dt - w_res_curvature_);
        judge_curvature(dt);
      }
    }
    w_res_prev_ = w_res_;
    residual_started_ = true;
  }
}

void InternalModelEstimator::judge_curvature(double dt) noexcept {
  constexpr int kMask = kPastResiduals - 1;
  const int n = std::clamp(static_cast<int>(std::lround(params_.neck_horizon_s() / dt)), 1, kMask);
  if (past_count_ >= n) {
    const PastResidual& then = past_[static_cast<std::size_t>((past_head_ - n) & kMask)];
    const double h = n * dt;
    const Eigen::Vector3d linear = then.r + h * then.rate;
    const Eigen::Vector3d curved = linear + 0.5 * h * h * then.curvature;
    const double lambda = dt / (kCurvatureJudgeTimeConstantS + dt);
    linear_error_ += lambda * ((w_res_ - linear).squaredNorm() - linear_error_);
    curved_error_ += lambda * ((w_res_ - curved).squaredNorm() - curved_error_);
  }
  past_head_ = (past_head_ + 1) & kMask;
  past_[static_cast<std::size_t>(past_head_)] = {w_res_, w_res_rate_, w_res_curvature_};
  past_count_ = std::min(past_count_ + 1, kPastResiduals);
}

double InternalModelEstimator::curvature_gain() const noexcept {
  return params_.residual_curvature && curved_error_ < linear_error_ ? 1.0 : 0.0;
}

namespace {

/// y' = (r - y) / tau from y0 over h, r ramping from r0 to c at a (> 0; else a step) then held;
/// decay = e^{-h/tau}.
double first_order_after(double y0, double r0, double c, double a, double tau, double h,
                         double decay) noexcept {
  const double gap = c - r0;
  if (!(a > 0.0) || gap == 0.0) return c + decay * (y0 - c);
  const double slope = std::copysign(a, gap);
  const double lag = slope * tau;  // a ramp is followed lag behind
  const double ramp_s = std::abs(gap) / a;
  if (h <= ramp_s) return r0 + slope * h - lag + (y0 - r0 + lag) * decay;
  const double decay_ramp = std::exp(-ramp_s / tau);
  const double y_reached = c - lag + (y0 - r0 + lag) * decay_ramp;
  return c + (y_reached - c) * (decay / decay_ramp);
}

}  // namespace

Eigen::Vector3d InternalModelEstimator::advance_torso_reference(double dt) noexcept {
  torso_reference_now_ = torso_reference_;
  Eigen::Vector3d mean;
  for (int i = 0; i < 3; ++i) mean(i) = lti::ramp_mean(torso_reference_(i), q_T_dot_(i), q_T_ddot_ramp_(i), dt);
  return mean;
}

double InternalModelEstimator::torso_time_constant() const noexcept {
  return std::max(params_.torso_time_constant_s, 1e-4);
}

double InternalModelEstimator::torso_decay(double latency_s) const noexcept {
  return std::exp(-latency_s / torso_time_constant());
}

void InternalModelEstimator::torso_at_action(double latency_s, double decay,
                                             Eigen::Vector3d& y) const noexcept {
  if (!params_.latency_compensation) {
    y = q_T_dot_;  // the command, as plain kFF
    return;
  }
  // The first-order response from its present state, the reference ramping on to the command.
  for (int i = 0; i < 3; ++i) {
    y(i) = first_order_after(torso_now_.velocity()(i), torso_reference_now_(i), q_T_dot_(i),
                             q_T_ddot_ramp_(i), torso_time_constant(), latency_s, decay);
  }
}

void InternalModelEstimator::disturbance_translation(const kin::HeadKinematicsData& data,
                                                     const Eigen::Vector3d& w,
                                                     Eigen::Vector3d& v) const noexcept {
  if (params_.disturbance_pivot == DisturbancePivot::torso) {
    Eigen::Matrix3d J_Tw_inv;
    bool invertible = false;
    data.J_TN.bottomLeftCorner<3, 3>().computeInverseWithCheck(J_Tw_inv, invertible,
                                                              kMinTorsoAxesDeterminant);
    if (invertible) {
      v.noalias() = data.J_TN.topLeftCorner<3, 3>() * (J_Tw_inv * w);
      return;
    }
  }
  v = w.cross(data.x_fp - data.x_imu);  // eq 14: a rotation about the IMU
}

void InternalModelEstimator::estimate(const kin::HeadKinematicsData& data,
                                      kin::KinStatus kin_status,
                                      FixationVelocity& x_fp_dot) const noexcept {
  Eigen::Vector3d y_T_neck;
  Eigen::Vector3d y_T_eyes;
  torso_at_action(params_.neck_latency_s(), torso_decay_neck_, y_T_neck);
  torso_at_action(params_.eye_latency_s(), torso_decay_eyes_, y_T_eyes);
  x_fp_dot.w.noalias() = data.J_TN.bottomLeftCorner<3, 3>() * y_T_neck;
  x_fp_dot.v.noalias() = data.J_TN.topLeftCorner<3, 3>() * y_T_eyes;
  const double h_N = horizon_scale_ * (params_.neck_horizon_s() + since_observation_s_);
  const double h_E = horizon_scale_ * (params_.eye_horizon_s() + since_observation_s_);
  const double c = 0.5 * curvature_gain();
  x_fp_dot.w += w_res_ + h_N * w_res_rate_ + (c * h_N * h_N) * w_res_curvature_;
  const Eigen::Vector3d r_eyes = w_res_ + h_E * w_res_rate_ + (c * h_E * h_E) * w_res_curvature_;
  if (kin_status == kin::KinStatus::ok) {
    Eigen::Vector3d v_res;
    disturbance_translation(data, r_eyes, v_res);
    x_fp_dot.v += v_res;
  }
  x_fp_dot.includes_own_neck_motion = false;
  x_fp_dot.v_own_neck.noalias() = data.J_TN.topRightCorner<3, 3>() * neck_at_eyes_.velocity();
  x_fp_dot.w_at_eyes.noalias() = data.J_TN.bottomLeftCorner<3, 3>() * y_T_eyes;
  x_fp_dot.w_at_eyes += r_eyes + neck_rotation(data, neck_at_eyes_.velocity());
  x_fp_dot.has_own_neck_translation = true;
}

}  // namespace gazestab::est
