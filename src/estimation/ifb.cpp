#include "estimation/ifb.hpp"

#include <cmath>

namespace gazestab::est {

void ifb_velocity(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                  const Eigen::Vector3d& w_S, FixationVelocity& x_fp_dot) noexcept {
  x_fp_dot.w.noalias() = data.R_root_imu * w_S;
  if (kin_status == kin::KinStatus::ok) {
    x_fp_dot.v = x_fp_dot.w.cross(data.x_fp - data.x_imu);
  } else {
    x_fp_dot.v.setZero();
  }
  x_fp_dot.includes_own_neck_motion = true;
  x_fp_dot.v_own_neck.setZero();
  x_fp_dot.w_at_eyes.setZero();
  x_fp_dot.has_own_neck_translation = false;
}

void apply_deadband(Eigen::Vector3d& w, double threshold) noexcept {
  if (threshold > 0.0 && (w.array().abs() < threshold).all()) w.setZero();
}

const char* to_string(BiasStatus status) noexcept {
  switch (status) {
    case BiasStatus::calibrating: return "calibrating";
    case BiasStatus::moving: return "moving";
    case BiasStatus::calibrated: return "calibrated";
  }
  return "unknown";
}

GyroBias::GyroBias(const GyroBiasParams& params) noexcept : params_(params) { reset(); }

void GyroBias::reset() noexcept {
  count_ = 0;
  mean_.setZero();
  filtered_.setZero();
  filter_initialized_ = false;
  b_.setZero();
  still_time_ = 0.0;
  status_ = params_.calibration_samples > 0 ? BiasStatus::calibrating : BiasStatus::calibrated;
}

void GyroBias::filter(const Eigen::Vector3d& x, double dt) noexcept {
  if (!filter_initialized_) {
    filtered_ = x;
    filter_initialized_ = true;
    return;
  }
  const double tau = params_.motion_filter_time_constant_s;
  const double alpha = (dt > 0.0 && std::isfinite(dt)) ? dt / (tau + dt) : 0.0;
  filtered_ += alpha * (x - filtered_);
}

BiasStatus GyroBias::calibrate(const Eigen::Vector3d& w_S, double dt) noexcept {
  if (status_ == BiasStatus::calibrated || !w_S.allFinite()) return status_;
  filter(w_S, dt);
  if (count_ > 0 && (filtered_ - mean_).norm() > params_.calibration_motion_threshold_rad_s) {
    // Motion inside the window: start again from this sample.
    status_ = BiasStatus::moving;
    count_ = 0;
    mean_.setZero();
    filtered_ = w_S;
  }
  ++count_;
  mean_ += (w_S - mean_) / static_cast<double>(count_);
  if (count_ >= params_.calibration_samples) {
    if (mean_.norm() > params_.max_bias_rad_s) {
      status_ = BiasStatus::moving;  // a steady turn, not a bias
      count_ = 0;
      mean_.setZero();
    } else {
      b_ = mean_;
      status_ = BiasStatus::calibrated;
      filter_initialized_ = false;
      still_time_ = 0.0;
    }
  }
  return status_;
}

bool GyroBias::track(const Eigen::Vector3d& w_S, bool commanded_motion, double dt) noexcept {
  if (status_ != BiasStatus::calibrated || params_.tracking_time_constant_s <= 0.0 ||
      !w_S.allFinite() || !(dt > 0.0) || !std::isfinite(dt)) {
    return false;
  }
  filter(w_S - b_, dt);
  if (commanded_motion || filtered_.norm() >= params_.stillness_threshold_rad_s) {
    still_time_ = 0.0;
    return false;
  }
  still_time_ += dt;
  if (still_time_ < params_.stillness_hold_s) return false;
  const double alpha = dt / (params_.tracking_time_constant_s + dt);
  const Eigen::Vector3d step = alpha * (w_S - b_);
  b_ += step;
  // The residual filter is relative to b: keep it consistent with the moved bias.
  filtered_ -= step;
  return true;
}

}  // namespace gazestab::est
