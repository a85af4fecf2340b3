// Physical joint dynamics of the simulated head: commanded velocity in, actual velocity and
// position out, at the 1 ms physics step. Fixed-size, no heap, no exceptions after construction.
#pragma once

#include <Eigen/Core>
#include <array>

#include "common/lti.hpp"
#include "sim/sim_params.hpp"

namespace gazestab::sim {

inline constexpr double kStepS = 1e-3;            ///< physics step, s
inline constexpr std::int64_t kStepNs = 1'000'000;  ///< physics step, ns

/// One joint's velocity loop: y = G(s) u, u the commanded velocity (firmware reference), y the
/// actual velocity. State-space (second order, omega_n = 1/Tw):
///   x = [y, y'], A = [[0, 1], [-omega_n^2, -2 zeta omega_n]], B = [0, K omega_n^2]
/// (first order: x = [y, 0], A = [[-1/tau, 0], [0, -1]], B = [K/tau, 0]).
/// The input passes through a ring of `delay_steps` samples first (dead time).
class VelocityPlant {
 public:
  VelocityPlant() = default;
  /// Not real-time (computes the discretisation). Precondition: validate() accepted `dyn`.
  explicit VelocityPlant(const JointDynamics& dyn);

  /// One 1 ms step with commanded velocity `u` (any unit; output in the same). Returns y.
  double step(double u) noexcept;
  double velocity() const noexcept { return x_(0); }
  /// Stops the joint (hard stop hit): state and delayed inputs in flight are cleared.
  void stop() noexcept;
  int delay_steps() const noexcept { return delay_steps_; }

 private:
  Eigen::Matrix2d Phi_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d Gamma_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
  std::array<double, JointDynamics::kMaxDelaySteps> ring_{};
  int delay_steps_ = 0;
  int head_ = 0;
};

/// The nine joints in robot-part order: velocity plants, position integration (trapezoidal)
/// and the robot's position limits (a joint reaching a limit stops there).
class JointPlant {
 public:
  using Vector9d = Eigen::Matrix<double, kNumJoints, 1>;

  /// Not real-time. Limits from `robot.joints[*].min_deg/max_deg`.
  JointPlant(const RobotDescription& robot, const SimParams& params);

  /// One 1 ms step. `commanded` = the boards' reference velocities, rad/s; `external` = an
  /// additive velocity applied after the joint dynamics (torso moved by an external agent), rad/s.
  void step(const Vector9d& commanded, const Vector9d& external) noexcept;

  const Vector9d& q() const noexcept { return q_; }        ///< true angles, rad
  const Vector9d& qdot() const noexcept { return qdot_; }  ///< true velocities, rad/s
  const VelocityPlant& plant(Joint j) const noexcept {
    return plants_[static_cast<std::size_t>(index(j))];
  }
  /// Number of steps each joint spent held at a limit (diagnostics).
  const std::array<std::uint32_t, kNumJoints>& limit_hits() const noexcept { return limit_hits_; }
  /// Per joint, the least distance to either position limit over every step so far, rad (0 once
  /// it reached a limit; the initial angle's distance before the first step).
  const Vector9d& closest_approach() const noexcept { return closest_; }

 private:
  std::array<VelocityPlant, kNumJoints> plants_{};
  Vector9d q_ = Vector9d::Zero();
  Vector9d qdot_ = Vector9d::Zero();
  Vector9d q_min_ = Vector9d::Zero();
  Vector9d q_max_ = Vector9d::Zero();
  Vector9d closest_ = Vector9d::Zero();
  std::array<std::uint32_t, kNumJoints> limit_hits_{};
};

}  // namespace gazestab::sim
