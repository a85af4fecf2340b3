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

/// Per joint (a limit is a per-joint fact): a velocity toward q_max (q_min) is scaled by
/// (q_max - q) / margin inside the margin, 0 at and beyond the limit; velocities away from the
/// limit are untouched. margin <= 0: only the stop at the limit. \return true when it changed.
bool slow_near_limits(Eigen::Vector3d& q_dot, const Eigen::Vector3d& q,
                      const Eigen::Vector3d& q_min, const Eigen::Vector3d& q_max,
                      double margin) noexcept;

/// Vergence floor: a negative vergence velocity is limited so that vergence + v dt stays >=
/// min; zero when vergence is already at or below it (increasing it is always allowed).
/// \return true when it changed.
bool vergence_floor(double& vergence_dot, double vergence, double vergence_min,
                    double dt) noexcept;

}  // namespace gazestab::stab
