#include "stabilization/dls.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/finite.hpp"

namespace gazestab::stab {

namespace {

/// The well-conditioned case without the SVD: when 1/|J^-1|_F (a lower bound of sigma_min)
/// reaches the threshold there is no damping, x = J^-1 b, and sigma_min comes from the
/// eigenvalues of J^T J in closed form (accurate there: sigma_min is not small). False when J
/// may be near the threshold or singular (the SVD decides), or J or b is not finite.
template <int N>
bool solve_undamped(const Eigen::Matrix<double, N, N>& J, const Eigen::Matrix<double, N, 1>& b,
                    const DlsParams& params, SigmaMin sigma_min, Eigen::Matrix<double, N, 1>& x,
                    DlsResult& result) noexcept {
  if constexpr (N != 3) {
    return false;
  } else {
    // J is not checked: a NaN in it makes the determinant NaN (not invertible), an infinity
    // the cofactors of the minors holding it, and with them J^-1, not finite (rejected below).
    if (!all_finite(b)) return false;
    Eigen::Matrix3d J_inv;
    bool invertible = false;
    J.computeInverseWithCheck(J_inv, invertible, 0.0);
    if (!invertible) return false;
    const double J_inv_norm2 = J_inv.squaredNorm();  // finite only if J_inv is
    if (!std::isfinite(J_inv_norm2) && !J_inv.allFinite()) return false;
    const double threshold = std::max(params.sigma_threshold, 0.0);
    if (J_inv_norm2 * threshold * threshold > 1.0) return false;
    x.noalias() = J_inv * b;
    result.lambda = 0.0;
    if (sigma_min == SigmaMin::skipped) {
      result.sigma_min = std::numeric_limits<double>::quiet_NaN();
      return true;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
    eigen.computeDirect((J.transpose() * J).eval(), Eigen::EigenvaluesOnly);
    result.sigma_min = std::sqrt(std::max(eigen.eigenvalues()(0), 0.0));  // increasing order
    return true;
  }
}

}  // namespace

template <int N>
DlsResult dls_solve(const Eigen::Matrix<double, N, N>& J, const Eigen::Matrix<double, N, 1>& b,
                    const DlsParams& params, Eigen::Matrix<double, N, 1>& x,
                    SigmaMin sigma_min) noexcept {
  DlsResult result;
  if (solve_undamped(J, b, params, sigma_min, x, result)) return result;
  x.setZero();
  if (!all_finite(J) || !all_finite(b)) return result;
  // Square fixed-size input: no QR preconditioner needed. GCC's -Wmaybe-uninitialized fires
  // inside Eigen's JacobiSVD on fixed sizes (a known false positive: the SVD writes every
  // singular value before returning).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  const Eigen::JacobiSVD<Eigen::Matrix<double, N, N>, Eigen::NoQRPreconditioner> svd(
      J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix<double, N, 1>& sigma = svd.singularValues();
  result.sigma_min = sigma(N - 1);  // sorted decreasingly
  double lambda2 = 0.0;
  if (result.sigma_min < params.sigma_threshold && params.sigma_threshold > 0.0) {
    const double ratio = result.sigma_min / params.sigma_threshold;
    lambda2 = params.lambda_max * params.lambda_max * (1.0 - ratio * ratio);
  }
  result.lambda = std::sqrt(lambda2);
  const Eigen::Matrix<double, N, 1> Utb = svd.matrixU().transpose() * b;
  for (int i = 0; i < N; ++i) {
    const double denominator = sigma(i) * sigma(i) + lambda2;
    if (denominator > 0.0) x += (sigma(i) * Utb(i) / denominator) * svd.matrixV().col(i);
  }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
  return result;
}

template DlsResult dls_solve<3>(const Eigen::Matrix<double, 3, 3>&,
                                const Eigen::Matrix<double, 3, 1>&, const DlsParams&,
                                Eigen::Matrix<double, 3, 1>&, SigmaMin) noexcept;
template DlsResult dls_solve<6>(const Eigen::Matrix<double, 6, 6>&,
                                const Eigen::Matrix<double, 6, 1>&, const DlsParams&,
                                Eigen::Matrix<double, 6, 1>&, SigmaMin) noexcept;

}  // namespace gazestab::stab
