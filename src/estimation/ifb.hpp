// Inertial feedback (iFB): the fixation-point motion measured by the head gyro, Roncone et al.
// 2014 eq 14, and the gyro bias (start-up calibration at rest, then slow online tracking while
// still, like the later iCub imuFilter).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::est {

/// w = R_root_imu w_S; v = w x (x_fp - x_imu) (the lever arm); includes_own_neck_motion = true.
/// Exact for a head rotating about an axis through the IMU origin; the IMU cannot see the
/// translation of its own origin.
/// \param[in]  data          kinematics of the current pose (x_fp, x_imu, R_root_imu).
/// \param[in]  kin_status    when not ok, x_fp is meaningless and v is set to zero (w kept).
/// \param[in]  w_S           bias-free gyro sample, rad/s, IMU sensor frame.
/// \param[out] x_fp_dot      [v; w], root frame.
void ifb_velocity(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                  const Eigen::Vector3d& w_S, FixationVelocity& x_fp_dot) noexcept;

/// The original stabilizer's dead-band: zero when every component is below the threshold.
/// \param[in,out] w          rad/s.
/// \param[in]     threshold  rad/s; <= 0 disables it.
void apply_deadband(Eigen::Vector3d& w, double threshold) noexcept;

struct GyroBiasParams {
  // The settable ones (bias_*): keys, units, ranges and defaults in the settings schema.
  /// Samples averaged by the start-up calibration. Original: 300 (3 s at 100 Hz);
  /// 0 disables calibration (bias 0, calibrated at once, e.g. an already filtered source).
  int calibration_samples = 300;
  /// Low-pass time constant of the gyro used by the motion and stillness tests (not for the
  /// bias itself), s. Removes sensor noise (MTx ~0.7 deg/s rms per axis at 100 Hz).
  double motion_filter_time_constant_s = 0.05;
  /// Calibration reports `moving` and restarts when the filtered sample leaves the running mean
  /// by more than this (norm), rad/s.
  double calibration_motion_threshold_rad_s = 0.034906585039886591;
  /// A calibrated bias above this (norm) is taken as the head turning steadily: `moving`, rad/s.
  /// MTx bias is well below 1 deg/s.
  double max_bias_rad_s = 0.052359877559829883;
  /// Online tracking runs only while |filtered (w_S - b)| stays below this, rad/s.
  double stillness_threshold_rad_s = 0.017453292519943295;
  /// ... for at least this long, with no motion commanded, s.
  double stillness_hold_s = 0.5;
  /// Time constant of the bias tracking, s; <= 0 disables tracking. 20 s is the
  /// original imuFilter gain 0.001 at 20 ms.
  double tracking_time_constant_s = 20.0;
};

enum class BiasStatus : std::uint8_t {
  calibrating,  ///< collecting samples at rest
  moving,       ///< the last calibration window saw motion; collecting again
  calibrated,   ///< bias available; online tracking may run
};

const char* to_string(BiasStatus status) noexcept;

/// Gyro bias b (rad/s, IMU sensor frame). Fixed size, no heap, everything noexcept.
class GyroBias {
 public:
  explicit GyroBias(const GyroBiasParams& params = {}) noexcept;

  /// Back to `calibrating` with no samples (or to `calibrated` with b = 0 when calibration is off).
  void reset() noexcept;

  /// Adds one start-up sample (head at rest). A filtered sample farther than the motion threshold
  /// from the running mean restarts the window and gives `moving`; after calibration_samples
  /// clean samples the mean becomes the bias (`calibrated`, or `moving` if above max_bias).
  /// Non-finite samples are ignored. After `calibrated`, further calls change nothing.
  /// \param[in] w_S  raw gyro, rad/s, sensor frame.   \param[in] dt  sample period, s.
  BiasStatus calibrate(const Eigen::Vector3d& w_S, double dt) noexcept;

  /// Online tracking (only once calibrated): b += dt/(tau + dt) (w_S - b) while the filtered
  /// residual has stayed under the stillness threshold for stillness_hold_s and no motion is
  /// commanded. \return true when b was updated this call.
  bool track(const Eigen::Vector3d& w_S, bool commanded_motion, double dt) noexcept;

  const Eigen::Vector3d& bias() const noexcept { return b_; }
  BiasStatus status() const noexcept { return status_; }
  int samples() const noexcept { return count_; }
  /// Time the head has been still (tracking condition true), s.
  double still_time() const noexcept { return still_time_; }

 private:
  void filter(const Eigen::Vector3d& x, double dt) noexcept;

  GyroBiasParams params_;
  BiasStatus status_ = BiasStatus::calibrating;
  int count_ = 0;
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d filtered_ = Eigen::Vector3d::Zero();
  bool filter_initialized_ = false;
  Eigen::Vector3d b_ = Eigen::Vector3d::Zero();
  double still_time_ = 0.0;
};

}  // namespace gazestab::est
