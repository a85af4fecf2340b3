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

bool slow_near_limits(Eigen::Vector3d& q_dot, const Eigen::Vector3d& q,
                      const Eigen::Vector3d& q_min, const Eigen::Vector3d& q_max,
                      double margin) noexcept {
  bool changed = false;
  for (int i = 0; i < 3; ++i) {
    double room = 0.0;
    if (q_dot(i) > 0.0) {
      room = q_max(i) - q(i);
    } else if (q_dot(i) < 0.0) {
      room = q(i) - q_min(i);
    } else {
      continue;
    }
    double scale = 1.0;
    if (room <= 0.0) {
      scale = 0.0;
    } else if (margin > 0.0 && room < margin) {
      scale = room / margin;
    }
    if (scale < 1.0) {
      q_dot(i) *= scale;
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
