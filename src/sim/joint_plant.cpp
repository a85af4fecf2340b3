#include "sim/joint_plant.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gazestab::sim {

VelocityPlant::VelocityPlant(const JointDynamics& dyn) {
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d B = Eigen::Vector2d::Zero();
  if (dyn.second_order) {
    lti::second_order(dyn.gain, dyn.Tw_s, dyn.zeta, A, B);
  } else {
    lti::first_order(dyn.gain, dyn.tau_s, A, B);
  }
  lti::zoh_discretize(A, B, kStepS, Phi_, Gamma_);
  delay_steps_ = static_cast<int>(std::lround(dyn.dead_time_s / kStepS));
}

double VelocityPlant::step(double u) noexcept {
  // Ring of the last delay_steps inputs: read the oldest, overwrite it with the newest.
  double u_delayed = u;
  if (delay_steps_ > 0) {
    const auto slot = static_cast<std::size_t>(head_);
    u_delayed = ring_[slot];
    ring_[slot] = u;
    head_ = (head_ + 1) % delay_steps_;
  }
  x_ = (Phi_ * x_ + Gamma_ * u_delayed).eval();
  return x_(0);
}

void VelocityPlant::stop() noexcept {
  x_.setZero();
  ring_.fill(0.0);
}

JointPlant::JointPlant(const RobotDescription& robot, const SimParams& params) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const auto j = static_cast<Joint>(i);
    const JointDynamics& dyn = i < 3 ? params.torso : (i < 6 ? params.neck : params.eyes);
    plants_[static_cast<std::size_t>(i)] = VelocityPlant(dyn);
    q_min_(i) = robot.joint(j).min_deg * kDeg;
    q_max_(i) = robot.joint(j).max_deg * kDeg;
    q_(i) = params.initial_q_deg[static_cast<std::size_t>(i)] * kDeg;
  }
  closest_ = (q_max_ - q_).cwiseMin(q_ - q_min_);
}

void JointPlant::step(const Vector9d& commanded, const Vector9d& external) noexcept {
  for (int i = 0; i < kNumJoints; ++i) {
    VelocityPlant& p = plants_[static_cast<std::size_t>(i)];
    const double v_prev = qdot_(i);
    const double v = p.step(commanded(i)) + external(i);
    double q = q_(i) + 0.5 * (v_prev + v) * kStepS;
    double v_out = v;
    // A hard stop: the joint rests at the limit while pushed outward.
    if (q > q_max_(i) || q < q_min_(i)) {
      q = q > q_max_(i) ? q_max_(i) : q_min_(i);
      p.stop();
      v_out = 0.0;
      ++limit_hits_[static_cast<std::size_t>(i)];
    }
    q_(i) = q;
    qdot_(i) = v_out;
    closest_(i) = std::min({closest_(i), q_max_(i) - q, q - q_min_(i)});
  }
}

}  // namespace gazestab::sim
