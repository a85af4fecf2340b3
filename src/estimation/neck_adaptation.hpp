// Online adaptation of the internal model's neck plant while the head runs: a recursive
// prediction-error estimator (Ljung's RPEM: Gauss-Newton recursive least squares on the
// output-error model) from our own neck commands to the neck encoders,
//   dq_hat_k = int_{t_{k-1}-a}^{t_k-a} G_N(s) e^{-(Td + 1 ms) s} q_N_dot_commanded dt   (3 axes)
//   e_k      = (q_N(t_k - a) - q_N(t_{k-1} - a)) - dq_hat_k(theta_lin)
//   psi_k    = d dq_hat_k / d theta   (analytic, at theta_lin; below)
//   theta   += P psi (e - psi (theta - theta_lin)) / (psi P psi' + R),  P likewise, / lambda
// with G_N(s) = K / (Tw^2 s^2 + 2 zeta Tw s + 1), a the encoder sample's age (smoothed), 1 ms the
// boards' cycle before a VELOCITY_MOVE acts, theta = (K, Tw, zeta, Td) relative to the configured
// model. Why these signals: a push moves the torso joints, never the neck's, so the command ->
// neck-encoder path does not see it at all (the gyro's residual does, and cannot tell a push
// from a model error); and the output error, unlike an ARX equation error, is not biased by the
// encoders' coarse quantization (0.088 deg, a 100 Hz difference of 8.8 deg/s).
// The sensitivities: dq_hat is linear in K (dq_hat / theta_K); with z = y / (Tw^2 s^2 + 2 zeta Tw
// s + 1), the model's velocity y once more through the plant's denominator (its sensitivity
// equations: dG/dzeta = -2 Tw s G / den, dG/dTw = -(2 Tw s^2 + 2 zeta s) G / den),
//   d dq_hat / d zeta = -2 Tw dz,   d dq_hat / d Tw = -2 zeta dz - 2 Tw dz',
// dz, dz' the change of [z, z'] over the increment, propagated exactly alongside the model
// (lti::zoh_discretize_cascade_2x2); and d dq_hat / d Td from the model state's sensitivity to its
// delay, carried across the re-discretizations (DelaySensitivity; not -dy, the shift of the
// integral's ends, which after each change of the delay is wrong for a few time constants).
// Bounded so that nothing external can drag the model away: each parameter within +-bound of the
// configured one; an update only when the sample carries information (excitation above the
// noise), forgetting only then, the covariance never above its start, an innovation beyond 10
// sigma (the neck held by something) skipped. theta moves every excited sample; the models are
// re-discretized and the new neck plant is offered at most every kUpdatePeriodS. Fixed size, no
// heap, noexcept.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "common/per_period.hpp"
#include "estimation/internal_model.hpp"
#include "robot/head_dynamics.hpp"

namespace gazestab::est {

struct NeckAdaptationParams {
  // Settings keys, units, ranges and defaults: settings schema, [estimation] model_adaptation*.
  bool enabled = true;
  /// Forgetting time constant: lambda = exp(-dt / memory_s) on each informative sample, s.
  double memory_s = 10.0;
  /// Each parameter stays within (1 +- bound) of the configured one (Td: +- bound x
  /// max(Td, 10 ms)).
  double bound = 0.5;
};

class NeckAdaptation {
 public:
  static constexpr int kParams = 4;  ///< K, Tw, zeta, Td
  using Vector = Eigen::Matrix<double, kParams, 1>;
  using Matrix = Eigen::Matrix<double, kParams, kParams>;
  /// The models are re-discretized at theta, and a new plant offered, at most this often, s.
  static constexpr double kUpdatePeriodS = 0.1;
  /// A VELOCITY_MOVE acts from the boards' next 1 ms cycle (counted in the sensing latency by
  /// the internal model, in the encoder path here), s.
  /// Scale of the relative Td (a configured Td near 0 still adapts by ms), s.
  static constexpr double kMinDeadTimeScaleS = 0.010;
  /// Measurement noise of one increment, rad: two samples of the neck encoders' quantization
  /// (11.375 ticks/deg), sqrt(2/12) x 0.088 deg.
  static constexpr double kIncrementNoiseRad = 0.036 * 0.017453292519943295;
  /// Start covariance (relative units): 0.3^2, the spread the adaptation is meant to cover.
  static constexpr double kInitialVariance = 0.09;
  /// An informative sample: |psi|^2 above this many R.
  static constexpr double kMinExcitation = 1.0;
  /// Innovations beyond this many sigma are skipped.
  static constexpr double kOutlierSigmas = 10.0;
  /// Cycles after a reset before updates (the models' delay lines fill), cycles.
  static constexpr int kWarmUpCycles = 20;

  NeckAdaptation(const NeckAdaptationParams& params, const SecondOrderResponse& configured) noexcept;

  /// The motion history is cleared (models at rest, no last sample); the estimate is kept.
  void reset() noexcept;
  /// Back to the configured model and the start covariance (and reset()).
  void restart() noexcept;

  /// One loop cycle, after the command of the previous cycle went out.
  /// \param[in] q_N        the neck encoders, rad, robot-part order.
  /// \param[in] q_N_age_s  age of that sample, s (>= dt: no new sample this cycle).
  /// \param[in] q_N_dot_commanded  our neck command of the previous cycle, rad/s.
  /// \return a new plant is ready (response()): at most every kUpdatePeriodS.
  bool update(const Eigen::Vector3d& q_N, double q_N_age_s,
              const Eigen::Vector3d& q_N_dot_commanded, double dt) noexcept;

  /// The plant at the current estimate.
  SecondOrderResponse response() const noexcept { return response_at(theta_); }
  const Vector& theta() const noexcept { return theta_; }
  const Matrix& covariance() const noexcept { return P_; }
  /// Informative samples used since restart().
  std::uint32_t updates() const noexcept { return updates_; }

 private:
  SecondOrderResponse response_at(const Vector& theta) const noexcept;
  /// The model at theta_lin_, the encoder age included; the cascade at the next step.
  void discretize_models() noexcept;
  /// The cascade's step matrices for the model's period and delay fraction.
  void discretize_cascade(double dt) noexcept;
  /// One step of the cascade alongside the model's last; accumulates the increments.
  void step_sensitivities() noexcept;
  /// One new encoder sample: the increment dq since the last against the models'.
  void sample(const Eigen::Vector3d& dq, double dt) noexcept;
  /// RLS on one sample's increments e (3 axes) with sensitivities psi (3 x kParams).
  void correct(const Eigen::Vector3d& e, const Eigen::Matrix<double, 3, kParams>& psi) noexcept;

  NeckAdaptationParams params_;
  SecondOrderResponse configured_;
  JointResponseModel model_;  ///< at theta_lin_
  /// The cascade [z, z'] per joint (column), and its step: w_k = Phi w + L x_{k-1} + Lambda1
  /// u_{k-n-2} + Lambda0 u_{k-n-1}, x and the delayed inputs the model's.
  Eigen::Matrix<double, 2, 3> w_ = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Matrix2d cascade_Phi_ = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d cascade_L_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d cascade_Lambda0_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d cascade_Lambda1_ = Eigen::Vector2d::Zero();
  DelaySensitivity delay_sensitivity_;  ///< of model_'s displacement, in its delay
  double cascade_dt_ = 0.0;  ///< the period the cascade is discretized for (0: not yet)
  Vector theta_ = Vector::Ones();
  Vector theta_lin_ = Vector::Ones();  ///< where the models are discretized
  Matrix P_ = Matrix::Identity() * kInitialVariance;
  /// Since the last sample, per joint (row): the model's displacement, dz, dz' and the
  /// displacement's derivative in the delay.
  Eigen::Matrix<double, 3, kParams> increments_ = Eigen::Matrix<double, 3, kParams>::Zero();
  Eigen::Matrix<double, 3, kParams> last_step_ = Eigen::Matrix<double, 3, kParams>::Zero();  ///< the last step's part of them
  Eigen::Vector3d q_last_ = Eigen::Vector3d::Zero();
  bool have_last_ = false;
  double age_s_ = -1.0;  ///< smoothed encoder age (< 0: none seen yet), s
  double since_discretized_s_ = 0.0;
  int warm_up_ = kWarmUpCycles;
  std::uint32_t updates_ = 0;
  PerPeriod forgetting_;  ///< lambda at the period
};

}  // namespace gazestab::est
