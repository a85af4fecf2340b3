#include "estimation/neck_adaptation.hpp"

#include <algorithm>
#include <cmath>

namespace gazestab::est {
namespace {

constexpr double kAgeSmoothing = 0.02;  // per sample: about a second at 100 Hz
constexpr double kIncrementVariance =
    NeckAdaptation::kIncrementNoiseRad * NeckAdaptation::kIncrementNoiseRad;  // R

}  // namespace

NeckAdaptation::NeckAdaptation(const NeckAdaptationParams& params,
                               const SecondOrderResponse& configured) noexcept
    : params_(params), configured_(configured) {
  for (JointResponseModel& m : models_) m.set_input_age_cycles(1);  // the previous cycle's command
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
  for (JointResponseModel& m : models_) m.reset();
  displacement_.setZero();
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
  const double encoder_delay_s = kBoardCycleS + std::max(age_s_, 0.0);
  for (int i = 0; i < kParams; ++i) {
    Vector theta = theta_lin_;
    if (i > 0) theta(i) += kSensitivityStep;
    const SecondOrderResponse r = response_at(theta);
    models_[static_cast<std::size_t>(i)].set_second_order(
        r.gain, r.natural_period_s, r.damping, r.dead_time_s + encoder_delay_s);
  }
  since_discretized_s_ = 0.0;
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
  for (int i = 0; i < kParams; ++i) {
    JointResponseModel& m = models_[static_cast<std::size_t>(i)];
    m.step(q_N_dot_commanded, dt);
    displacement_.col(i) += m.displacement();
  }
  since_discretized_s_ += dt;
  if (warm_up_ > 0) --warm_up_;
  const bool fresh = q_N.allFinite() && q_N_age_s >= 0.0 && q_N_age_s < dt;
  if (fresh) {
    age_s_ = age_s_ < 0.0 ? q_N_age_s : age_s_ + kAgeSmoothing * (q_N_age_s - age_s_);
    // The models are delayed by the mean age; this sample is (q_N_age_s - age_s_) older, and the
    // models' motion over that part of the cycle belongs to the next increment. Without it a
    // loop whose period does not divide the encoders' (4 ms against 5) spans 4, 4, 4, 8 ms of
    // model for 5 ms increments, and K comes out 10 % low.
    const double shift_s = q_N_age_s - age_s_;
    Eigen::Matrix<double, 3, kParams> carry;
    for (int i = 0; i < kParams; ++i) carry.col(i) = shift_s * models_[static_cast<std::size_t>(i)].velocity();
    displacement_ -= carry;
    if (have_last_ && warm_up_ == 0) sample(q_N - q_last_, dt);
    q_last_ = q_N;
    have_last_ = true;
    displacement_ = carry;
  }
  if (since_discretized_s_ + 1e-9 < kUpdatePeriodS || (theta_.array() == theta_lin_.array()).all()) {
    return false;
  }
  theta_lin_ = theta_;
  discretize_models();
  return true;
}

void NeckAdaptation::sample(const Eigen::Vector3d& dq, double dt) noexcept {
  Eigen::Matrix<double, 3, kParams> psi;
  psi.col(0) = displacement_.col(0) / theta_lin_(0);  // the increment is linear in K
  for (int i = 1; i < kParams; ++i) {
    psi.col(i) = (displacement_.col(i) - displacement_.col(0)) / kSensitivityStep;
  }
  if (!(psi.squaredNorm() > kMinExcitation * kIncrementVariance) || !psi.allFinite()) return;
  // Forgetting, only while informed.
  P_ /= forgetting_(dt, [this](double h) { return std::exp(-h / std::max(params_.memory_s, h)); });
  correct(dq - displacement_.col(0), psi);
}

}  // namespace gazestab::est
