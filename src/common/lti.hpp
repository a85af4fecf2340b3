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

/// Below this T sqrt(det A) zoh_discretize_2x2 takes the series: its Gamma = A^-1 (Phi - I) B
/// is two terms of order T cancelling to one of order T^2 (relative error ~ 8 zeta eps / (wn T)).
inline constexpr double kMinClosedFormArgument = 0.01;

/// e^{mu T} c, e^{mu T} s and e^{mu T} c - 1 of zoh_discretize_2x2, each to its own precision,
/// and e^{mu T} (0 where it underflows, w T > 300) for the cascade's series at small w T.
struct ExponentialTerms {
  double ec = 0.0, es = 0.0, ec_minus_1 = 0.0, e = 0.0;
};

/// c - 1 and s for x = w T, w = sqrt(|d|): cos and sin(x)/w (d < 0), cosh and sinh(x)/w (d > 0).
inline void oscillation_terms(double d, double w, double T, double& c_minus_1, double& s) noexcept {
  const double x = w * T;
  if (x < 1e-4) {  // critical damping: sin(x)/x, sinh(x)/x to 1e-17, c - 1 = -+x^2/2 (1 -+ x^2/12)
    const double x2 = d > 0.0 ? x * x : -x * x;
    s = T * (1.0 + x2 / 6.0);
    c_minus_1 = 0.5 * x2 * (1.0 + x2 / 12.0);
  } else if (d < 0.0) {
    const double h = std::sin(0.5 * x);
    c_minus_1 = -2.0 * h * h;
    s = std::sin(x) / w;
  } else {
    const double h = std::sinh(0.5 * x);
    c_minus_1 = 2.0 * h * h;
    s = std::sinh(x) / w;
  }
}

inline ExponentialTerms exponential_terms(double mu, double d, double T) noexcept {
  const double w = std::sqrt(std::abs(d));
  const double muT = mu * T;
  ExponentialTerms t;
  if (d > 0.0 && w * T > 300.0) {  // cosh, sinh = e^x / 2 in double (e^{mu T} alone underflows)
    t.ec = 0.5 * std::exp(muT + w * T);
    t.es = t.ec / w;
    t.ec_minus_1 = t.ec - 1.0;  // ec < 1/2: stable, mu + w < 0
    t.e = std::exp(muT);
    return t;
  }
  double c_minus_1 = 0.0, s = T;
  oscillation_terms(d, w, T, c_minus_1, s);
  double e = 0.0, em1 = 0.0;  // e^{mu T} and e^{mu T} - 1
  if (std::abs(muT) < 0.5) {
    em1 = std::expm1(muT);
    e = 1.0 + em1;
  } else {
    e = std::exp(muT);
    em1 = e - 1.0;
  }
  t.ec = e * (1.0 + c_minus_1);
  t.es = e * s;
  t.ec_minus_1 = em1 + e * c_minus_1;
  t.e = e;
  return t;
}

/// mu = tr A / 2 and N = A - mu I of a 2 x 2 A, with N^2 = d I, d = mu^2 - det A.
struct TracelessPart {
  double mu = 0.0, d = 0.0;
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
};

inline TracelessPart traceless_part(const Eigen::Matrix2d& A) noexcept {
  TracelessPart p;
  p.mu = 0.5 * A.trace();
  p.d = 0.25 * (A(0, 0) - A(1, 1)) * (A(0, 0) - A(1, 1)) + A(0, 1) * A(1, 0);
  p.N = A;
  p.N.diagonal().array() -= p.mu;
  return p;
}

/// Phi = e^{mu T} (c I + s N) and Gamma = A^-1 (Phi - I) B from the exponential terms.
inline void closed_form_zoh(const Eigen::Matrix2d& N, const Eigen::Matrix2d& A_inv,
                            const Eigen::Vector2d& B, const ExponentialTerms& t,
                            Eigen::Matrix2d& Phi, Eigen::Vector2d& Gamma) noexcept {
  Phi = t.es * N;
  Phi.diagonal().array() += t.ec;
  Eigen::Matrix2d Phi_minus_I = t.es * N;  // on its own: Phi may be 1e-20 and Phi - I near -I
  Phi_minus_I.diagonal().array() += t.ec_minus_1;
  Gamma.noalias() = A_inv * (Phi_minus_I * B);
}

/// zoh_discretize for a 2 x 2 A with det A > 0 (the joint responses; A_inv its inverse) in
/// closed form. By Cayley-Hamilton, with mu = tr A / 2, N = A - mu I, N^2 = d I, d = mu^2 - det A:
///   e^{A T} = e^{mu T} (c I + s N),
/// c = cos(x), s = sin(x) / w with w = sqrt(-d) (underdamped), cosh(x) and sinh(x) / w with
/// w = sqrt(d) (overdamped), x = w T; s = T sin(x) / x with its series as x -> 0 (critical
/// damping: no division by a vanishing w). Gamma = A^-1 (Phi - I) B, with Phi - I formed on its
/// own, without the cancellation of e^{mu T} c - 1 (expm1; c - 1 = -2 sin^2(x/2), 2 sinh^2(x/2)).
/// Not the series' bits: within 1e-12 of them (joint_response_model_test).
inline void zoh_discretize_2x2(const Eigen::Matrix2d& A, const Eigen::Matrix2d& A_inv,
                               const Eigen::Vector2d& B, double T, Eigen::Matrix2d& Phi,
                               Eigen::Vector2d& Gamma) noexcept {
  if (!(T * std::sqrt(A.determinant()) >= kMinClosedFormArgument)) {
    zoh_discretize<2>(A, B, T, Phi, Gamma);
    return;
  }
  const TracelessPart p = traceless_part(A);
  closed_form_zoh(p.N, A_inv, B, exponential_terms(p.mu, p.d, T), Phi, Gamma);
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

/// Below this T sqrt(det A) zoh_discretize_cascade_2x2 takes the series: Lambda = A^-1 (L B -
/// E Gamma) cancels further than Gamma (for the joint responses' E, L B and E Gamma agree to
/// order T^2 and Lambda is of order T^3), and carries Gamma's own rounding up by 1 / (wn T)^2.
inline constexpr double kMinCascadeClosedFormArgument = 0.03;

/// Below this w T the cascade's q = (T c - s) / (2 d) takes its series (T c - s cancels to T^3 / 3).
inline constexpr double kMinCascadeOscillation = 0.1;

/// e^{mu T} q, q = ds/dd = (T c - s) / (2 d), of zoh_discretize_cascade_2x2: below w T = 0.1
/// its series e^{mu T} T^3 / 2 sum_k 2k (d T^2)^(k-1) / (2k + 1)! (to 1e-14; d T^2 = +-(w T)^2).
inline double exponential_derivative_term(double d, double T, const ExponentialTerms& t) noexcept {
  const double u = d * T * T;
  if (std::abs(u) < kMinCascadeOscillation * kMinCascadeOscillation) {
    return t.e * (0.5 * T * T * T) * (1.0 / 3.0 + u * (1.0 / 30.0 + u * (1.0 / 840.0 + u / 45360.0)));
  }
  return (T * t.ec - t.es) / (2.0 * d);
}

/// zoh_discretize_cascade for a 2 x 2 A with det A > 0 (A_inv its inverse) in closed form. The
/// cascade is the derivative of the system in A along E (for x' = (A + eps E) x + B u, dx/deps
/// is w), so L = DPhi(A)[E] and Lambda = DGamma(A)[E]: from zoh_discretize_2x2's
/// Phi = e^{mu T} (c I + s N), c and s functions of d with dc/dd = T s / 2, ds/dd = q,
///   L = T dmu Phi + e^{mu T} ((T s / 2) dd I + q dd N + s dN),
///   dmu = tr E / 2, dN = E - dmu I, dd = (a00 - a11) (e00 - e11) / 2 + a01 e10 + a10 e01,
///   Lambda = A^-1 (L B - E Gamma)   (the derivative of A Gamma = (Phi - I) B).
/// Below T sqrt(det A) = 0.03 the series (zoh_discretize_cascade). Not the series' bits: within
/// 1e-12 of the exponential (joint_response_model_test).
inline void zoh_discretize_cascade_2x2(const Eigen::Matrix2d& A, const Eigen::Matrix2d& A_inv,
                                       const Eigen::Vector2d& B, const Eigen::Matrix2d& E, double T,
                                       Eigen::Matrix2d& Phi, Eigen::Vector2d& Gamma,
                                       Eigen::Matrix2d& L, Eigen::Vector2d& Lambda) noexcept {
  if (!(T * std::sqrt(A.determinant()) >= kMinCascadeClosedFormArgument)) {
    zoh_discretize_cascade<2>(A, B, E, T, Phi, Gamma, L, Lambda);
    return;
  }
  const TracelessPart p = traceless_part(A);
  const ExponentialTerms t = exponential_terms(p.mu, p.d, T);
  closed_form_zoh(p.N, A_inv, B, t, Phi, Gamma);
  const double dmu = 0.5 * E.trace();
  const double dd = 0.5 * (A(0, 0) - A(1, 1)) * (E(0, 0) - E(1, 1)) + A(0, 1) * E(1, 0) + A(1, 0) * E(0, 1);
  Eigen::Matrix2d dN = E;
  dN.diagonal().array() -= dmu;
  L = (T * dmu) * Phi + (exponential_derivative_term(p.d, T, t) * dd) * p.N + t.es * dN;
  L.diagonal().array() += 0.5 * T * t.es * dd;
  Lambda.noalias() = A_inv * (L * B - E * Gamma);
}

}  // namespace gazestab::lti
