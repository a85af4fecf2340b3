#include "stabilization/stabilizer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/finite.hpp"

namespace gazestab::stab {

const char* to_string(Law law) noexcept {
  const auto i = static_cast<std::size_t>(law);
  return i < kLawNames.size() ? kLawNames[i].data() : "unknown";
}

const char* to_string(StabStatus status) noexcept {
  switch (status) {
    case StabStatus::ok: return "ok";
    case StabStatus::eyes_singular: return "eyes singular (parallel optical axes)";
    case StabStatus::invalid_kinematics: return "invalid kinematics";
    case StabStatus::non_finite_estimate: return "non-finite estimate";
    case StabStatus::non_finite_output: return "non-finite output";
  }
  return "unknown";
}

namespace {

/// What the commands are divided by for a velocity loop of static gain k: k when the joint is
/// stronger than commanded (k in (1, 5]), else 1. A weaker joint is not driven harder: measured
/// with a neck 30 % weak (gazestab-slip Exp A, the model matched), dividing by 0.685 cost 5-13
/// points of reduction in kFF, iFB and fused (docs/results.md); a non-finite k is ignored.
double actuator_gain(double k) noexcept { return k > 1.0 && k <= 5.0 ? k : 1.0; }
constexpr double kDegToRad = std::numbers::pi / 180.0;
}  // namespace

Stabilizer::Stabilizer(const RobotDescription& robot, const StabilizerParams& params) noexcept
    : params_(params), depth_m_(params.depth_m) {
  for (int i = 0; i < 3; ++i) {
    const JointSpec& neck = robot.joints[static_cast<std::size_t>(index(Joint::neck_pitch) + i)];
    const JointSpec& eye = robot.joints[static_cast<std::size_t>(index(Joint::eyes_tilt) + i)];
    neck_min_(i) = neck.min_deg * kDegToRad;
    neck_max_(i) = neck.max_deg * kDegToRad;
    eye_min_(i) = eye.min_deg * kDegToRad;
    eye_max_(i) = eye.max_deg * kDegToRad;
  }
  reset();
}

void Stabilizer::reset() noexcept {
  integral_w_.setZero();
  prev_q_N_dot_.setZero();
  prev_q_E_dot_.setZero();
  x_fp_ref_.setZero();
  has_reference_ = false;
  x_s_ref_pending_ = true;
}

void Stabilizer::set_reference(const Eigen::Vector3d& x_fp_ref) noexcept {
  if (!x_fp_ref.allFinite()) return;
  x_fp_ref_ = x_fp_ref;
  has_reference_ = true;
  x_s_ref_pending_ = true;
}

bool Stabilizer::set_depth(double depth_m) noexcept {
  if (!std::isfinite(depth_m) || depth_m < 0.0) return false;
  depth_m_ = depth_m;
  x_s_ref_pending_ = true;
  return true;
}

Eigen::Vector3d Stabilizer::hold_velocity(const kin::HeadKinematicsData& data,
                                          const StabilizationPoint& point) noexcept {
  Eigen::Vector3d error = data.x_fp - x_fp_ref_;
  if (!point.at_fixation_point()) {
    if (x_s_ref_pending_) {
      // x_s of the held fixation point: on the line from the eyes to it, at the depth.
      const Eigen::Vector3d o_c = 0.5 * (data.o_left + data.o_right);
      x_s_ref_ = o_c + depth_m_ * (x_fp_ref_ - o_c).normalized();
      x_s_ref_pending_ = false;
    }
    error = point.error(error, point.x_s(data.x_fp) - x_s_ref_);
  }
  const double norm = error.norm();
  if (norm > params_.position_error_limit) error *= params_.position_error_limit / norm;
  return params_.position_gain * error;
}

StabStatus Stabilizer::stop(StabStatus status, StabilizerCommand& command) noexcept {
  command.q_N_dot.setZero();
  command.q_E_dot.setZero();
  command.status = status;
  prev_q_N_dot_.setZero();
  prev_q_E_dot_.setZero();
  return status;
}

StabStatus Stabilizer::update(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                              const kin::JointVector& q, const est::FixationVelocity& x_fp_dot,
                              double dt, StabilizerCommand& command) noexcept {
  command.limited = 0;
  if (kin_status == kin::KinStatus::non_finite_joints || !all_finite(q)) {
    return stop(StabStatus::invalid_kinematics, command);
  }
  if (!x_fp_dot.all_finite() || !std::isfinite(dt) || !(dt > 0.0)) {
    return stop(StabStatus::non_finite_estimate, command);
  }
  const bool eyes_valid = kin_status == kin::KinStatus::ok;

  // Rotation to cancel: the estimate, or K times its integral (integral neck law, feedback only).
  est::FixationVelocity target = x_fp_dot;
  if (params_.integral_neck && x_fp_dot.includes_own_neck_motion && params_.law != Law::eyes_only) {
    integral_w_ += x_fp_dot.w * dt;
    const Eigen::Vector3d limit = Eigen::Vector3d::Constant(params_.integral_limit);
    const Eigen::Vector3d clamped = integral_w_.cwiseMin(limit).cwiseMax(-limit);
    if (clamped != integral_w_) command.limited |= kIntegralClamp;
    integral_w_ = clamped;
    target.w = params_.integral_gain * integral_w_;
  }

  // Position hold: x_fp_dot += k (x_fp - x_fp_ref), so the commanded motion pulls x_fp back.
  const StabilizationPoint point = stabilization_point(data, depth_m_);
  if (eyes_valid) {
    if (!has_reference_) set_reference(data.x_fp);
    if (params_.position_gain > 0.0) target.v += hold_velocity(data, point);
  }

  Eigen::Vector3d q_N_dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d q_E_dot = Eigen::Vector3d::Zero();
  StabStatus status = eyes_valid ? StabStatus::ok : StabStatus::eyes_singular;
  // The solves' conditioning is not kept: sigma_min is not computed where the inverse suffices.
  constexpr SigmaMin kSigma = SigmaMin::skipped;
  if (!eyes_valid) {
    // x_fp undefined: the neck can still cancel the rotation, the eyes stay still.
    if (params_.law != Law::eyes_only) neck_law(data, target.w, params_.dls, q_N_dot, kSigma);
  } else {
    switch (params_.law) {
      case Law::decoupled: decoupled_law(data, point, target, params_.dls, q_N_dot, q_E_dot, kSigma); break;
      case Law::full: full_law(data, point, target, params_.dls, q_N_dot, q_E_dot); break;
      case Law::eyes_only:
        eye_law(data, point, target.v, eyes_base_rotation(data, target, q_N_dot), params_.dls, q_E_dot, kSigma);
        break;
    }
  }

  // A joint that reaches K > 1 times its command is commanded what it must reach over K.
  const double neck_gain = actuator_gain(x_fp_dot.neck_gain);
  const double eye_gain = actuator_gain(x_fp_dot.eye_gain);
  q_N_dot /= neck_gain;
  q_E_dot /= eye_gain;

  const LimitParams& lim = params_.limits;
  if (saturate_velocity(q_N_dot, lim.neck_max_velocity)) command.limited |= kNeckVelocity;
  if (saturate_velocity(q_E_dot, lim.eye_max_velocity)) command.limited |= kEyeVelocity;
  if (saturate_acceleration(q_N_dot, prev_q_N_dot_, lim.neck_max_acceleration, dt)) {
    command.limited |= kNeckAcceleration;
  }
  if (saturate_acceleration(q_E_dot, prev_q_E_dot_, lim.eye_max_acceleration, dt)) {
    command.limited |= kEyeAcceleration;
  }
  const Eigen::Vector3d q_N = q.segment<3>(index(Joint::neck_pitch));
  const Eigen::Vector3d q_E = q.segment<3>(index(Joint::eyes_tilt));
  if (slow_near_limits(q_N_dot, q_N, neck_min_, neck_max_, lim.neck_max_acceleration, lim.stop, neck_gain)) {
    command.limited |= kNeckPosition;
  }
  if (slow_near_limits(q_E_dot, q_E, eye_min_, eye_max_, lim.eye_max_acceleration, lim.stop, eye_gain)) {
    command.limited |= kEyePosition;
  }
  if (vergence_floor(q_E_dot(2), q_E(2), lim.vergence_min, dt)) command.limited |= kVergenceFloor;

  if (!all_finite(q_N_dot) || !all_finite(q_E_dot)) {
    return stop(StabStatus::non_finite_output, command);
  }
  command.q_N_dot = q_N_dot;
  command.q_E_dot = q_E_dot;
  command.status = status;
  prev_q_N_dot_ = q_N_dot;
  prev_q_E_dot_ = q_E_dot;
  return status;
}

}  // namespace gazestab::stab
