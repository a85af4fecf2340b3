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
/// Squarings s that bring an exponent of infinity norm `norm` to at most 1/2, and 2^-s.
inline int series_squarings(double norm, double& scale) noexcept {
  int squarings = 0;
  scale = 1.0;
  while (norm > 0.5 && squarings < 60) {
    norm *= 0.5;
    scale *= 0.5;
    ++squarings;
  }
  return squarings;
}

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
  double scale = 1.0;  // 2^-squarings
  const int squarings = series_squarings(norm, scale);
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

/// The cascade x' = A x + B u, w' = A w + E x (a second copy of the system, driven by E x), u
/// held over T: x(T) = Phi x(0) + Gamma u, w(T) = Phi w(0) + L x(0) + Lambda u. The exponential
/// of [[A, 0, B], [E, A, 0], [0, 0, 0]] T by the same scaling and squaring as zoh_discretize,
/// on its blocks: the k-th term's are (A T)^k / k!, D_k = (D_{k-1} A T + (A T)^{k-1} E T) / k,
/// (A T)^{k-1} B T / k! and D_{k-1} B T / k; each term and squaring three N x N products.
template <int N>
inline void zoh_discretize_cascade(const Eigen::Matrix<double, N, N>& A,
                                   const Eigen::Matrix<double, N, 1>& B,
                                   const Eigen::Matrix<double, N, N>& E, double T,
                                   Eigen::Matrix<double, N, N>& Phi, Eigen::Matrix<double, N, 1>& Gamma,
                                   Eigen::Matrix<double, N, N>& L,
                                   Eigen::Matrix<double, N, 1>& Lambda) noexcept {
  using Square = Eigen::Matrix<double, N, N>;
  using Column = Eigen::Matrix<double, N, 1>;
  double norm = 0.0;  // the block matrix's infinity norm
  for (int i = 0; i < N; ++i) {
    const double a = A.row(i).cwiseAbs().sum();
    norm = std::max(norm, std::max(a + std::abs(B(i)), a + E.row(i).cwiseAbs().sum()) * std::abs(T));
  }
  double scale = 1.0;
  const int squarings = series_squarings(norm, scale);
  const Square As = A * (T * scale);
  const Square Es = E * (T * scale);
  const Column Bs = B * (T * scale);
  Phi.setIdentity();
  L.setZero();
  Gamma.setZero();
  Lambda.setZero();
  Square P = Square::Identity();  // (A T)^k / k!
  Square D = Square::Zero();      // D_k
  for (int k = 1; k <= 18; ++k) {
    const double inv_k = 1.0 / static_cast<double>(k);
    Gamma += (P * Bs) * inv_k;
    Lambda += (D * Bs) * inv_k;
    D = ((D * As + P * Es) * inv_k).eval();
    P = ((P * As) * inv_k).eval();
    Phi += P;
    L += D;
  }
  for (int s = 0; s < squarings; ++s) {
    Lambda = (L * Gamma + Phi * Lambda + Lambda).eval();
    Gamma = (Phi * Gamma + Gamma).eval();
    L = (L * Phi + Phi * L).eval();
    Phi = (Phi * Phi).eval();
  }
}

}  // namespace gazestab::lti
