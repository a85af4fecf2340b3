// Joint velocity responses as small linear systems, discretised exactly (zero-order hold):
//   second order  K / (Tw^2 s^2 + 2 zeta Tw s + 1),  first order  K / (tau s + 1),
// state x = [y, y_dot] (second order) or [y, unused] (first order), input the commanded velocity.
// One implementation for the simulated plant (src/sim) and the controller's internal model of it
// (src/estimation). Fixed size, bounded work, no heap.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace gazestab::lti {

inline void second_order(double gain, double natural_period_s, double damping, Eigen::Matrix2d& A,
                         Eigen::Vector2d& B) noexcept {
  const double wn = 1.0 / natural_period_s;
  A << 0.0, 1.0, -wn * wn, -2.0 * damping * wn;
  B << 0.0, gain * wn * wn;
}

inline void first_order(double gain, double time_constant_s, Eigen::Matrix2d& A,
                        Eigen::Vector2d& B) noexcept {
  A << -1.0 / time_constant_s, 0.0, 0.0, -1.0;
  B << gain / time_constant_s, 0.0;
}

/// Phi = e^{A T}, Gamma = int_0^T e^{A s} ds B, from exp([A B; 0 0] T) by scaling and squaring
/// of a Taylor series (scaled norm < 1/2, order 18: error << 1e-16). N states (2 for the joint
/// responses; 3 when the identification integrates the velocity to a position).
template <int N>
inline void zoh_discretize(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, 1>& B,
                           double T, Eigen::Matrix<double, N, N>& Phi,
                           Eigen::Matrix<double, N, 1>& Gamma) noexcept {
  using Augmented = Eigen::Matrix<double, N + 1, N + 1>;
  Augmented M = Augmented::Zero();
  M.template topLeftCorner<N, N>() = A * T;
  M.template topRightCorner<N, 1>() = B * T;
  int squarings = 0;
  double scale = 1.0;  // 2^-squarings
  double norm = M.cwiseAbs().rowwise().sum().maxCoeff();
  while (norm > 0.5 && squarings < 60) {
    norm *= 0.5;
    scale *= 0.5;
    ++squarings;
  }
  const Augmented Ms = M * scale;
  Augmented E = Augmented::Identity();
  Augmented term = Augmented::Identity();
  for (int k = 1; k <= 18; ++k) {
    term = (term * Ms) / static_cast<double>(k);
    E += term;
  }
  for (int s = 0; s < squarings; ++s) E = (E * E).eval();
  Phi = E.template topLeftCorner<N, N>();
  Gamma = E.template topRightCorner<N, 1>();
}

}  // namespace gazestab::lti
