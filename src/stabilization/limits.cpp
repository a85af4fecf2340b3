#include "stabilization/limits.hpp"

#include <algorithm>
#include <cmath>

namespace gazestab::stab {

namespace {
/// min(1, min_i limit_i / |x_i|), limit_i >= 0.
double scale_to(const Eigen::Vector3d& x, const Eigen::Vector3d& limit) noexcept {
  double scale = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double a = std::abs(x(i));
    const double l = std::max(limit(i), 0.0);
    if (a > l) scale = std::min(scale, l / a);
  }
  return scale;
}
}  // namespace

bool saturate_velocity(Eigen::Vector3d& q_dot, const Eigen::Vector3d& max_velocity) noexcept {
  const double scale = scale_to(q_dot, max_velocity);
  if (scale >= 1.0) return false;
  q_dot *= scale;
  return true;
}

bool saturate_acceleration(Eigen::Vector3d& q_dot, const Eigen::Vector3d& q_dot_prev,
                           const Eigen::Vector3d& max_acceleration, double dt) noexcept {
  if (!(dt > 0.0)) return false;
  const Eigen::Vector3d change = q_dot - q_dot_prev;
  const double scale = scale_to(change, max_acceleration * dt);
  if (scale >= 1.0) return false;
  q_dot = q_dot_prev + scale * change;
  return true;
}

double stopping_speed(double room, double a, double latency_s) noexcept {
  if (!(room > 0.0)) return 0.0;
  return 2.0 * room / (latency_s + std::sqrt(latency_s * latency_s + 2.0 * room / a));
}

bool slow_near_limits(Eigen::Vector3d& q_dot, const Eigen::Vector3d& q, const Eigen::Vector3d& q_min,
                      const Eigen::Vector3d& q_max, const Eigen::Vector3d& deceleration,
                      const StopParams& stop, double gain) noexcept {
  bool changed = false;
  for (int i = 0; i < 3; ++i) {
    if (q_dot(i) == 0.0) continue;
    const double room = q_dot(i) > 0.0 ? q_max(i) - stop.margin - q(i) : q(i) - q_min(i) - stop.margin;
    const double cap = stopping_speed(room, deceleration(i), stop.latency_s) / gain;
    if (std::abs(q_dot(i)) > cap) {
      q_dot(i) = std::copysign(cap, q_dot(i));
      changed = true;
    }
  }
  return changed;
}

bool vergence_floor(double& vergence_dot, double vergence, double vergence_min,
                    double dt) noexcept {
  if (!(vergence_dot < 0.0)) return false;
  const double room = vergence - vergence_min;
  if (room <= 0.0 || !(dt > 0.0)) {
    vergence_dot = 0.0;
    return true;
  }
  if (vergence_dot * dt < -room) {
    vergence_dot = -room / dt;
    return true;
  }
  return false;
}

}  // namespace gazestab::stab
