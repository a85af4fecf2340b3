// Joint velocity responses as small linear systems, discretised exactly (zero-order hold):
//   second order  K / (Tw^2 s^2 + 2 zeta Tw s + 1),  first order  K / (tau s + 1),
// state x = [y, y_dot] (second order) or [y, unused] (first order), input the commanded velocity.
// One implementation for the simulated plant (src/sim) and the controller's internal model of it
// (src/estimation). Fixed size, bounded work, no heap.
#pragma once

#include <Eigen/Core>
#include <algorithm>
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

/// Phi = e^{A T}, Gamma = int_0^T e^{A s} ds B, from exp([A B; 0 0] T) = [Phi Gamma; 0 1] by
/// scaling and squaring of a Taylor series (scaled norm < 1/2, order 18: error << 1e-16), on the
/// blocks: the augmented matrix's last row stays zero, so each term is an N x N product and a
/// matrix-vector one (for N = 2 the same numbers, bit for bit, as the 3 x 3 products, at 40 % of
/// their instructions). N states (2 for the joint responses; 3 when the identification
/// integrates the velocity to a position).
template <int N>
inline void zoh_discretize(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, 1>& B,
                           double T, Eigen::Matrix<double, N, N>& Phi,
                           Eigen::Matrix<double, N, 1>& Gamma) noexcept {
  using Square = Eigen::Matrix<double, N, N>;
  using Column = Eigen::Matrix<double, N, 1>;
  const Square AT = A * T;
  const Column BT = B * T;
  double norm = 0.0;  // the augmented matrix's infinity norm
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, 1, N + 1> row;
    row << AT.row(i), BT(i);
    norm = std::max(norm, row.cwiseAbs().sum());
  }
  int squarings = 0;
  double scale = 1.0;  // 2^-squarings
  while (norm > 0.5 && squarings < 60) {
    norm *= 0.5;
    scale *= 0.5;
    ++squarings;
  }
  const Square As = AT * scale;
  const Column Bs = BT * scale;
  Phi.setIdentity();
  Gamma.setZero();
  Square term = Square::Identity();  // the series' k-th term: (A T)^k / k! and (A T)^(k-1) B T / k!
  for (int k = 1; k <= 18; ++k) {
    Gamma += (term * Bs) / static_cast<double>(k);
    term = (term * As) / static_cast<double>(k);
    Phi += term;
  }
  for (int s = 0; s < squarings; ++s) {
    Gamma = (Phi * Gamma + Gamma).eval();
    Phi = (Phi * Phi).eval();
  }
}

/// A board's velocity reference after a VELOCITY_MOVE: it ramps to the command c at the move's
/// acceleration a (> 0; else a step). Returns the mean over dt and moves r to its value at the end.
inline double ramp_mean(double& r, double c, double a, double dt) noexcept {
  const double gap = c - r;
  if (!(a > 0.0) || !(dt > 0.0) || std::abs(gap) <= a * dt) {
    const double reached_s = a > 0.0 && dt > 0.0 ? std::abs(gap) / a : 0.0;
    r = c;
    return dt > 0.0 ? c - gap * reached_s / (2.0 * dt) : c;
  }
  const double step = std::copysign(a * dt, gap);
  r += step;
  return r - 0.5 * step;
}

}  // namespace gazestab::lti
