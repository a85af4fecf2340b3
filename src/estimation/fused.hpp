// Fused estimate (the paper's future work, sec. V): the kFF prediction plus the part of the gyro
// that neither the torso prediction nor our own neck motion explains (external pushes),
//   w_fused(t) = w_kff(t) + [w_gyro(t) - w_kff(t - L) - w_neck(t - L)]
//   v_fused(t) = v_kff(t) + w_res(t) x (x_fp - x_imu),
// the predictions delayed by the sensing latency L so self-motion is anticipated, not fed back.
#pragma once

#include <Eigen/Core>
#include <array>

#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::est {

struct FusedParams {
  /// Delay between a joint motion and the gyro seeing it (sensor + transport + motor
  /// response), s. Rounded to whole loop cycles, at most FusedEstimator::kMaxDelayCycles - 1.
  /// The authors identified a 27 ms dead time gyro-to-neck. Default 0.03 s; sane 0..0.25.
  double latency_s = 0.03;
};

/// Fixed-size ring of past predicted head rotations; no heap.
class FusedEstimator {
 public:
  static constexpr int kMaxDelayCycles = 64;

  explicit FusedEstimator(const FusedParams& params = {}) noexcept : params_(params) { reset(); }

  /// Clears the ring (the past predictions are zero: the robot is taken as at rest).
  void reset() noexcept;

  /// Delay, in cycles, used for the given dt: round(latency / dt) clamped to [0, 63].
  int delay_cycles(double dt) const noexcept;

  /// \param[in]  data        kinematics of the current pose.
  /// \param[in]  kin_status  when not ok, the lever-arm term is dropped (v = v_kff).
  /// \param[in]  q_T_dot     torso velocities, rad/s, robot-part order.
  /// \param[in]  q_N_dot     measured neck velocities (differentiated encoders), rad/s.
  /// \param[in]  w_S         bias-free gyro, rad/s, sensor frame.
  /// \param[in]  dt          loop period, s.
  /// \param[out] x_fp_dot    disturbance [v; w], includes_own_neck_motion = false.
  void update(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
              const Eigen::Vector3d& q_T_dot, const Eigen::Vector3d& q_N_dot,
              const Eigen::Vector3d& w_S, double dt, FixationVelocity& x_fp_dot) noexcept;

  /// Records the prediction without a gyro sample (IMU stale), so the ring stays aligned.
  /// \param[out] x_fp_dot  the kFF prediction alone.
  void predict_only(const kin::HeadKinematicsData& data, const Eigen::Vector3d& q_T_dot,
                    const Eigen::Vector3d& q_N_dot, FixationVelocity& x_fp_dot) noexcept;

  /// The gyro rotation left unexplained in the last update(), rad/s, root frame.
  const Eigen::Vector3d& residual() const noexcept { return w_res_; }

 private:
  /// Pushes the prediction of this cycle and returns the one made `delay` cycles ago.
  Eigen::Vector3d push(const Eigen::Vector3d& w_predicted, int delay) noexcept;

  FusedParams params_;
  std::array<Eigen::Vector3d, kMaxDelayCycles> ring_{};
  int head_ = 0;  ///< index of the newest entry
  Eigen::Vector3d w_res_ = Eigen::Vector3d::Zero();
};

}  // namespace gazestab::est
