// The estimator the loop runs: the internal model stepped once per cycle, one configured source
// (none | kFF | iFB | fused) behind one call that reads it or not, the gyro bias, the torso
// encoder differentiator and the stale-IMU fall-back.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <string_view>

#include "estimation/fixation_velocity.hpp"
#include "estimation/ifb.hpp"
#include "estimation/internal_model.hpp"
#include "estimation/kff.hpp"
#include "estimation/stability_guard.hpp"
#include "estimation/neck_adaptation.hpp"
#include "estimation/sensing_latency.hpp"
#include "estimation/velocity_differentiator.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::est {

enum class Source : std::uint8_t { none, kff, ifb, fused };
/// Names of Source, by value: to_string, the settings ([estimation] source) and the docs.
inline constexpr std::array<std::string_view, 4> kSourceNames{"none", "kff", "ifb", "fused"};
/// Where kFF takes q_T_dot from.
enum class TorsoVelocitySource : std::uint8_t {
  commanded,  ///< the torso's velocity commands read off the bus
  encoders,   ///< differentiated torso encoders
};
inline constexpr std::array<std::string_view, 2> kTorsoVelocitySourceNames{"commanded", "encoders"};
/// What replaces an iFB / fused estimate while the IMU is stale or its bias not calibrated.
enum class ImuFallback : std::uint8_t { kff, zero };
inline constexpr std::array<std::string_view, 2> kImuFallbackNames{"kff", "zero"};

const char* to_string(Source source) noexcept;

struct EstimatorParams {
  Source source = Source::kff;
  TorsoVelocitySource torso_velocity = TorsoVelocitySource::commanded;
  ImuFallback imu_fallback = ImuFallback::kff;
  VelocityDifferentiatorParams torso_differentiator{};  ///< torso boards broadcast every 4 ms
  GyroBiasParams bias{};
  // Settings keys, units, ranges and defaults: settings schema, [estimation].
  /// Original dead-band on the bias-free gyro (each component below it -> 0), rad/s; 0 = off
  /// (the original used 1.1 deg/s after calibration).
  double gyro_deadband_rad_s = 0.0;
  /// iFB separates our own neck motion from the gyro with the internal model (the disturbance
  /// drives the neck open loop, latency-compensated; the eyes see the neck's modelled motion).
  /// false: the paper's iFB on the raw gyro (total head motion; the neck by the integral law).
  bool ifb_own_motion_model = true;
  /// kFF takes the internal model's prediction (the torso's modelled velocity when the neck and
  /// the eyes act, the eyes see our neck's modelled motion) instead of the torso command through
  /// J_TN at once (the paper's kFF, false). Only with TorsoVelocitySource::commanded.
  bool kff_own_motion_model = true;
  InternalModelParams model{};
  /// The model's residual filters while the source is iFB or fused (model_ifb_*, model_fused_*):
  /// NaN = the model's own (model.residual_cutoff_hz, model.rate_time_constant_s).
  struct ResidualFilters {
    double cutoff_hz = std::numeric_limits<double>::quiet_NaN();
    double rate_time_constant_s = std::numeric_limits<double>::quiet_NaN();
  };
  ResidualFilters ifb_filters{};
  ResidualFilters fused_filters{};
  /// Watches the neck command while the model's residual is fed back (iFB with its own-motion
  /// model, fused) and shortens the model's latency horizon on a limit cycle.
  StabilityGuardParams guard{};
  /// The model's neck plant adapted online from our neck commands and the neck encoders.
  NeckAdaptationParams adaptation{};
  /// The model's sensing latency tracked online (gyro against the encoders' rotation).
  SensingLatencyParams latency{};
};

/// Everything the loop hands over each cycle.
struct EstimatorInputs {
  kin::JointVector q = kin::JointVector::Zero();  ///< measured joints, rad, robot-part order
  Eigen::Vector3d q_T_dot_commanded = Eigen::Vector3d::Zero();  ///< torso commands, rad/s
  /// The acceleration the boards ramp the torso commands with, rad/s^2; 0 = a step.
  Eigen::Vector3d q_T_ddot_ramp = Eigen::Vector3d::Zero();
  /// Our own neck command of the previous cycle (the one the boards are executing now), rad/s,
  /// robot-part order: the internal model predicts our own head rotation from it.
  Eigen::Vector3d q_N_dot_commanded = Eigen::Vector3d::Zero();
  /// Age of the neck's positions in q (the oldest of the three), s: the model adaptation uses a
  /// sample when it is younger than a cycle (by default never: a caller must say it is new).
  double q_N_age_s = std::numeric_limits<double>::infinity();
  /// Mean age of the torso's and the neck's positions in q (two boards broadcasting apart), s:
  /// the sensing latency's alignment of the encoders with the gyro.
  double q_TN_age_s = std::numeric_limits<double>::infinity();
  Eigen::Vector3d w_S = Eigen::Vector3d::Zero();  ///< raw gyro, rad/s, IMU sensor frame
  double w_S_age_s = 0.0;  ///< how long ago the loop received w_S, s
  bool gyro_new = true;           ///< w_S is a new sample (the bias tracker uses only those)
  bool commanded_motion = false;  ///< we or the torso are being commanded (freezes bias tracking)
};

/// What the caller logs outside the loop (compare with the last copy it logged).
struct EstimatorStatus {
  Source configured = Source::kff;
  Source active = Source::kff;       ///< what produced the last output (after fall-back)
  bool imu_stale = false;
  bool fallback = false;             ///< active != configured: the IMU, or the guard's open loop
  std::uint32_t fallback_changes = 0;  ///< counts fall-back entries and exits
  BiasStatus bias = BiasStatus::calibrating;
  GuardStatus guard{};  ///< the stability guard: state, trips, retries, horizon factor
};

class Estimator {
 public:
  explicit Estimator(const EstimatorParams& params = {}) noexcept;

  /// Back to start: differentiator, internal model (the configured neck plant again), bias
  /// (re-calibration needed) and status.
  void reset() noexcept;
  /// Clears the motion history (differentiator, internal model) but keeps the calibrated bias.
  void reset_motion() noexcept;
  /// Another source from the next update on (a switch at run time): the motion history cleared,
  /// the stability guard started again for it, the bias kept (a gyro source without one falls
  /// back until it is calibrated).
  void set_source(Source source) noexcept;

  /// One start-up calibration sample (head at rest). \return the bias status.
  BiasStatus calibrate_bias(const Eigen::Vector3d& w_S, double dt) noexcept;

  /// The caller's IMU watchdog.
  void set_imu_stale(bool stale) noexcept { status_.imu_stale = stale; }

  /// \param[in] data        kinematics at inputs.q.
  /// \param[in] kin_status  result of kin::compute.
  /// \param[in] dt          loop period, s.
  /// \return x_fp_dot [v; w] in the root frame (zero when the source is none or fell back to zero).
  const FixationVelocity& update(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                                 const EstimatorInputs& inputs, double dt) noexcept;

  const FixationVelocity& x_fp_dot() const noexcept { return x_fp_dot_; }
  const EstimatorStatus& status() const noexcept { return status_; }
  const GyroBias& bias() const noexcept { return bias_; }
  const InternalModelEstimator& model() const noexcept { return model_; }
  const NeckAdaptation& adaptation() const noexcept { return adaptation_; }
  const SensingLatency& latency() const noexcept { return latency_; }
  const EstimatorParams& params() const noexcept { return params_; }
  /// q_T_dot used by kFF in the last update, rad/s.
  const Eigen::Vector3d& q_T_dot() const noexcept { return q_T_dot_; }

 private:
  /// The model predicts the torso's motion and kFF reads that prediction (fused; kFF with its
  /// own-motion model on the torso commands). Otherwise the model sees no torso (iFB has no
  /// feed-forward) and kFF is the paper's.
  bool model_feeds_forward() const noexcept;
  /// The active source's estimate is the internal model's.
  bool reads_model(Source active) const noexcept;
  /// q_T_dot_ for this cycle (the commands or the differentiated encoders).
  void update_torso_velocity(const EstimatorInputs& inputs, double dt) noexcept;
  /// The neck plant's and the sensing latency's adaptation; the model follows their offers.
  void adapt_model(const kin::HeadKinematicsData& data, const EstimatorInputs& inputs,
                   bool gyro_ok, const Eigen::Vector3d& w_S, double dt) noexcept;
  /// Bias tracking and dead-band. \param[out] w_S  bias-free gyro (zero unless usable).
  /// \return the gyro is usable (not stale, bias calibrated, finite).
  bool update_gyro(const EstimatorInputs& inputs, double dt, Eigen::Vector3d& w_S) noexcept;
  /// The residual filters of `source` into the model.
  void apply_residual_filters(Source source) noexcept;
  /// The configured source or its IMU fall-back; updates the status. \return the active source.
  Source select_source(bool imu_ok) noexcept;
  /// x_fp_dot_ of a source that does not read the model: eq 13, eq 14 or zero.
  void write_without_model(Source active, const kin::HeadKinematicsData& data,
                           kin::KinStatus kin_status, const Eigen::Vector3d& w_S) noexcept;

  EstimatorParams params_;
  VelocityDifferentiator<3> torso_diff_;
  GyroBias bias_;
  InternalModelEstimator model_;
  StabilityGuard guard_;
  NeckAdaptation adaptation_;
  SensingLatency latency_;
  FixationVelocity x_fp_dot_{};
  EstimatorStatus status_{};
  Eigen::Vector3d q_T_dot_ = Eigen::Vector3d::Zero();
};

}  // namespace gazestab::est
