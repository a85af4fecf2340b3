#include "estimation/fused.hpp"

#include <cmath>

#include "estimation/kff.hpp"

namespace gazestab::est {

void FusedEstimator::reset() noexcept {
  for (Eigen::Vector3d& w : ring_) w.setZero();
  head_ = 0;
  w_res_.setZero();
}

int FusedEstimator::delay_cycles(double dt) const noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt) || !(params_.latency_s > 0.0)) return 0;
  const double cycles = std::round(params_.latency_s / dt);
  if (!(cycles < static_cast<double>(kMaxDelayCycles - 1))) return kMaxDelayCycles - 1;
  return static_cast<int>(cycles);
}

Eigen::Vector3d FusedEstimator::push(const Eigen::Vector3d& w_predicted, int delay) noexcept {
  head_ = (head_ + 1) % kMaxDelayCycles;
  ring_[static_cast<std::size_t>(head_)] = w_predicted;
  const int past = (head_ - delay + kMaxDelayCycles) % kMaxDelayCycles;
  return ring_[static_cast<std::size_t>(past)];
}

void FusedEstimator::predict_only(const kin::HeadKinematicsData& data,
                                  const Eigen::Vector3d& q_T_dot, const Eigen::Vector3d& q_N_dot,
                                  FixationVelocity& x_fp_dot) noexcept {
  kff_velocity(data, q_T_dot, x_fp_dot);
  push(x_fp_dot.w + neck_rotation(data, q_N_dot), 0);
  w_res_.setZero();
}

void FusedEstimator::update(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                            const Eigen::Vector3d& q_T_dot, const Eigen::Vector3d& q_N_dot,
                            const Eigen::Vector3d& w_S, double dt,
                            FixationVelocity& x_fp_dot) noexcept {
  kff_velocity(data, q_T_dot, x_fp_dot);
  const Eigen::Vector3d w_predicted_past =
      push(x_fp_dot.w + neck_rotation(data, q_N_dot), delay_cycles(dt));
  w_res_.noalias() = data.R_root_imu * w_S;
  w_res_ -= w_predicted_past;
  x_fp_dot.w += w_res_;
  if (kin_status == kin::KinStatus::ok) x_fp_dot.v += w_res_.cross(data.x_fp - data.x_imu);
  x_fp_dot.includes_own_neck_motion = false;
}

}  // namespace gazestab::est
