#include "estimation/neck_adaptation.hpp"

#include <algorithm>
#include <cmath>

#include "common/lti.hpp"

namespace gazestab::est {
namespace {

constexpr double kAgeSmoothing = 0.02;  // per sample: about a second at 100 Hz
constexpr double kIncrementVariance =
    NeckAdaptation::kIncrementNoiseRad * NeckAdaptation::kIncrementNoiseRad;  // R

}  // namespace

NeckAdaptation::NeckAdaptation(const NeckAdaptationParams& params,
                               const SecondOrderResponse& configured) noexcept
    : params_(params), configured_(configured) {
  model_.set_input_age_cycles(1);  // the previous cycle's command
  restart();
}

void NeckAdaptation::restart() noexcept {
  theta_.setOnes();
  theta_lin_.setOnes();
  P_ = Matrix::Identity() * kInitialVariance;
  updates_ = 0;
  age_s_ = -1.0;
  discretize_models();
  reset();
}

void NeckAdaptation::reset() noexcept {
  model_.reset();
  w_.setZero();
  delay_sensitivity_.reset();
  increments_.setZero();
  last_step_.setZero();
  have_last_ = false;
  warm_up_ = kWarmUpCycles;
}

SecondOrderResponse NeckAdaptation::response_at(const Vector& theta) const noexcept {
  const double Td_scale = std::max(configured_.dead_time_s, kMinDeadTimeScaleS);
  return {theta(0) * configured_.gain, theta(1) * configured_.natural_period_s,
          theta(2) * configured_.damping,
          std::max(configured_.dead_time_s + (theta(3) - 1.0) * Td_scale, 0.0)};
}

void NeckAdaptation::discretize_models() noexcept {
  const SecondOrderResponse r = response_at(theta_lin_);
  model_.set_second_order(r.gain, r.natural_period_s, r.damping,
                          r.dead_time_s + kBoardCycleS + std::max(age_s_, 0.0));
  cascade_dt_ = 0.0;  // after the model's own discretization, at the next step
  since_discretized_s_ = 0.0;
}

void NeckAdaptation::discretize_cascade(double dt) noexcept {
  const SecondOrderResponse r = response_at(theta_lin_);
  Eigen::Matrix2d A;
  Eigen::Vector2d B;
  lti::second_order(r.gain, r.natural_period_s, r.damping, A, B);
  Eigen::Matrix2d E = Eigen::Matrix2d::Zero();  // z'' = wn^2 (y - z) - 2 zeta wn z'
  E(1, 0) = -A(1, 0);
  const Eigen::Matrix2d A_inv = A.inverse();  // det = 1/Tw^2 > 0
  // The delayed input changes f into the step, as in the model: the f part, then the rest.
  const double f = model_.delay_fraction_s();
  Eigen::Matrix2d Phi_rest, L_rest;
  Eigen::Vector2d Gamma_rest, Lambda_rest;
  lti::zoh_discretize_cascade_2x2(A, A_inv, B, E, dt - f, Phi_rest, Gamma_rest, L_rest, Lambda_rest);
  cascade_Lambda0_ = Lambda_rest;
  if (f > 0.0) {
    Eigen::Matrix2d Phi_f, L_f;
    Eigen::Vector2d Gamma_f, Lambda_f;
    lti::zoh_discretize_cascade_2x2(A, A_inv, B, E, f, Phi_f, Gamma_f, L_f, Lambda_f);
    cascade_Phi_.noalias() = Phi_rest * Phi_f;
    delay_sensitivity_.discretize(A, B, cascade_Phi_, Phi_rest);
    cascade_L_.noalias() = Phi_rest * L_f + L_rest * Phi_f;
    cascade_Lambda1_.noalias() = Phi_rest * Lambda_f + L_rest * Gamma_f;
  } else {
    cascade_Phi_ = Phi_rest;
    delay_sensitivity_.discretize(A, B, Phi_rest, Phi_rest);
    cascade_L_ = L_rest;
    cascade_Lambda1_.setZero();
  }
  cascade_dt_ = dt;
}

void NeckAdaptation::step_sensitivities() noexcept {
  const Eigen::Matrix<double, 2, 3> w_prev = w_;
  w_.noalias() = cascade_Phi_ * w_prev;
  w_.noalias() += cascade_L_ * model_.state_before_step();
  w_.noalias() += cascade_Lambda1_ * model_.delayed_input(2).transpose();
  w_.noalias() += cascade_Lambda0_ * model_.delayed_input(1).transpose();
  last_step_.col(0) = model_.displacement();
  last_step_.middleCols<2>(1) = (w_ - w_prev).transpose();
  last_step_.col(3) = delay_sensitivity_.step(model_);
  increments_ += last_step_;
}

void NeckAdaptation::correct(const Eigen::Vector3d& e,
                             const Eigen::Matrix<double, 3, kParams>& psi) noexcept {
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Matrix<double, 1, kParams> phi = psi.row(axis);
    const Vector P_phi = P_ * phi.transpose();
    const double S = phi.dot(P_phi) + kIncrementVariance;
    const double innovation = e(axis) - phi.dot(theta_ - theta_lin_);
    if (innovation * innovation > kOutlierSigmas * kOutlierSigmas * S) continue;
    const Vector gain = P_phi / S;
    theta_ += gain * innovation;
    P_ -= gain * P_phi.transpose();
  }
  // Symmetric, bounded: never more uncertain than at the start.
  P_ = (0.5 * (P_ + P_.transpose())).eval();
  const double start_trace = kParams * kInitialVariance;
  if (P_.trace() > start_trace) P_ *= start_trace / P_.trace();
  for (int i = 0; i < kParams; ++i) {
    theta_(i) = std::clamp(theta_(i), 1.0 - params_.bound, 1.0 + params_.bound);
  }
  ++updates_;
}

bool NeckAdaptation::update(const Eigen::Vector3d& q_N, double q_N_age_s,
                            const Eigen::Vector3d& q_N_dot_commanded, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return false;
  model_.step(q_N_dot_commanded, dt);
  if (dt != cascade_dt_) discretize_cascade(dt);
  step_sensitivities();
  since_discretized_s_ += dt;
  if (warm_up_ > 0) --warm_up_;
  const bool fresh = q_N.allFinite() && q_N_age_s >= 0.0 && q_N_age_s < dt;
  if (fresh) {
    age_s_ = age_s_ < 0.0 ? q_N_age_s : age_s_ + kAgeSmoothing * (q_N_age_s - age_s_);
    // The model is delayed by the mean age; this sample is (q_N_age_s - age_s_) older, and the
    // increments over that part of the cycle (at the last step's rate) belong to the next one. Without it a
    // loop whose period does not divide the encoders' (4 ms against 5) spans 4, 4, 4, 8 ms of
    // model for 5 ms increments, and K comes out 10 % low.
    const double shift_s = q_N_age_s - age_s_;
    const Eigen::Matrix<double, 3, kParams> carry = (shift_s / dt) * last_step_;
    increments_ -= carry;
    if (have_last_ && warm_up_ == 0) sample(q_N - q_last_, dt);
    q_last_ = q_N;
    have_last_ = true;
    increments_ = carry;
  }
  if (since_discretized_s_ + 1e-9 < kUpdatePeriodS || (theta_.array() == theta_lin_.array()).all()) {
    return false;
  }
  theta_lin_ = theta_;
  discretize_models();
  return true;
}

void NeckAdaptation::sample(const Eigen::Vector3d& dq, double dt) noexcept {
  const SecondOrderResponse r = response_at(theta_lin_);
  const auto dz = increments_.col(1);
  const auto dz_rate = increments_.col(2);
  // Td moves the delay unless it or the model's delay is held at 0.
  const double Td_scale = std::max(configured_.dead_time_s, kMinDeadTimeScaleS);
  const bool delay_free = r.dead_time_s > 0.0 &&
                          (model_.delay_cycles() > 0 || model_.delay_fraction_s() > 0.0);
  Eigen::Matrix<double, 3, kParams> psi;  // per relative parameter: d/dtheta = x_configured d/dx
  psi.col(0) = increments_.col(0) / theta_lin_(0);  // the increment is linear in K
  psi.col(1) = configured_.natural_period_s * (-2.0 * r.damping * dz - 2.0 * r.natural_period_s * dz_rate);
  psi.col(2) = configured_.damping * (-2.0 * r.natural_period_s * dz);
  psi.col(3) = (delay_free ? Td_scale : 0.0) * increments_.col(3);
  if (!(psi.squaredNorm() > kMinExcitation * kIncrementVariance) || !psi.allFinite()) return;
  // Forgetting, only while informed.
  P_ /= forgetting_(dt, [this](double h) { return std::exp(-h / std::max(params_.memory_s, h)); });
  correct(dq - increments_.col(0), psi);
}

}  // namespace gazestab::est
