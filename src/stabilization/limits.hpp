// Shaping of the velocity references: velocity and acceleration saturation, slowdown near the
// position limits, the vergence floor. Three joints at a time (neck or eyes), rad and rad/s.
#pragma once

#include <Eigen/Core>

namespace gazestab::stab {

/// Velocity saturation by scaling the whole vector, q_dot *= min(1, min_i max_i / |q_dot_i|):
/// the direction is kept, so the part of the disturbance that is compensated stays along it and
/// the gaze only lags instead of veering off (a per-joint clamp would change the direction and
/// move the fixation point sideways). \return true when it scaled.
bool saturate_velocity(Eigen::Vector3d& q_dot, const Eigen::Vector3d& max_velocity) noexcept;

/// Acceleration saturation against the previous command: the change q_dot - q_dot_prev is scaled
/// as a whole so that |change_i| <= max_acceleration_i dt (direction kept for the same reason;
/// all joints reach the new reference together). dt <= 0 leaves q_dot unchanged.
/// \return true when it scaled.
bool saturate_acceleration(Eigen::Vector3d& q_dot, const Eigen::Vector3d& q_dot_prev,
                           const Eigen::Vector3d& max_acceleration, double dt) noexcept;

/// How a joint approaching a position limit is slowed: so that it can still stop `margin` inside
/// the limit, reacting `latency_s` after the position it was commanded from and then
/// decelerating at its acceleration limit. Close to the margin the cap is a proportional approach,
/// v = room / latency_s, and the joint answers L late (the reading's age, the held cycle, the
/// velocity loop's dead time and lag): room' = -room(t - L) / latency_s creeps up to the margin
/// without overshoot only for latency_s >= e L, so latency_s is e times the joint's L, not L.
struct StopParams {
  double latency_s = 0.15;                   ///< s, >= 0
  double margin = 0.0043633231299858239;     ///< rad, >= 0 (0.25 deg)
};

/// The highest speed from which a joint reacting after `latency_s` and then decelerating at `a`
/// covers at most `room`: v T + v^2 / (2 a) = room, v = a (sqrt(T^2 + 2 room / a) - T)
/// (computed as 2 room / (T + sqrt(T^2 + 2 room / a))); 0 for room <= 0. a > 0.
double stopping_speed(double room, double a, double latency_s) noexcept;

/// Per joint (a limit is a per-joint fact): a velocity toward q_max (q_min) is capped at
/// stopping_speed(q_max - margin - q, deceleration_i, latency) / gain, 0 at and beyond the
/// margin; velocities away from the limit are untouched. `gain` >= 1: the joint reaches that
/// many times its command (the stabilizer's actuator gain). \return true when it changed.
bool slow_near_limits(Eigen::Vector3d& q_dot, const Eigen::Vector3d& q, const Eigen::Vector3d& q_min,
                      const Eigen::Vector3d& q_max, const Eigen::Vector3d& deceleration,
                      const StopParams& stop, double gain) noexcept;

/// Vergence floor: a negative vergence velocity is limited so that vergence + v dt stays >=
/// min; zero when vergence is already at or below it (increasing it is always allowed).
/// \return true when it changed.
bool vergence_floor(double& vergence_dot, double vergence, double vergence_min,
                    double dt) noexcept;

}  // namespace gazestab::stab
