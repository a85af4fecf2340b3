// An independent reference for the internal model's joint responses (RK4 on the delayed
// linear system) and the command sequence the internal-model tests feed it.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "estimation/internal_model.hpp"

namespace gazestab::test {

/// Reference for the internal model, computed independently: y = G(s) e^{-D s} u by RK4 at a
/// fine step on x' = A x + B u(t - D), u(t) = u_j on [j dt, (j+1) dt). D and dt are whole
/// multiples of the fine step, so the input is constant over every sub-step.
struct ReferenceJoint {
  Eigen::Matrix2d A;
  Eigen::Vector2d B;
  double delay_s, dt;
  static constexpr double kH = 1e-4;
  std::vector<Eigen::Vector3d> inputs;  ///< u_j
  Eigen::Matrix<double, 2, 3> x = Eigen::Matrix<double, 2, 3>::Zero();
  double t = 0.0;

  static ReferenceJoint second_order(double K, double Tw, double zeta, double D, double dt) {
    ReferenceJoint r{};
    const double wn = 1.0 / Tw;
    r.A << 0.0, 1.0, -wn * wn, -2.0 * zeta * wn;
    r.B << 0.0, K * wn * wn;
    r.delay_s = D;
    r.dt = dt;
    return r;
  }
  static ReferenceJoint first_order(double tau, double D, double dt) {
    ReferenceJoint r{};
    r.A << -1.0 / tau, 0.0, 0.0, -1.0;
    r.B << 1.0 / tau, 0.0;
    r.delay_s = D;
    r.dt = dt;
    return r;
  }
  Eigen::Vector3d u_at(double time) const {
    const long j = std::lround(std::floor(time / dt + 1e-9));
    if (time < 0.0 || j < 0 || j >= static_cast<long>(inputs.size())) return Eigen::Vector3d::Zero();
    return inputs[static_cast<std::size_t>(j)];
  }
  /// Velocity at time `t_end` (advances the integration).
  Eigen::Vector3d velocity_at(double t_end) {
    while (t < t_end - 0.5 * kH) {
      const Eigen::RowVector3d u = u_at(t + 0.5 * kH - delay_s).transpose();
      const auto f = [&](const Eigen::Matrix<double, 2, 3>& s) -> Eigen::Matrix<double, 2, 3> {
        return A * s + B * u;
      };
      const Eigen::Matrix<double, 2, 3> k1 = f(x), k2 = f(x + 0.5 * kH * k1),
                                        k3 = f(x + 0.5 * kH * k2), k4 = f(x + kH * k3);
      x += kH / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      t += kH;
    }
    return x.row(0).transpose();
  }
};

inline Eigen::Vector3d command_at(int k) {  // a step, a reversal and a ramp, different per joint
  if (k < 5) return Eigen::Vector3d::Zero();
  if (k < 25) return Eigen::Vector3d(0.3, -0.1, 0.2);
  if (k < 40) return Eigen::Vector3d(-0.2, 0.15, 0.0);
  return Eigen::Vector3d(0.01 * (k - 40), 0.0, -0.005 * (k - 40));
}

/// The documented sensing latency (InternalModelParams' default), s.
inline const double kSensingLatency = est::InternalModelParams{}.sensing_latency_s;

}  // namespace gazestab::test
