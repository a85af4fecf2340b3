#include "stabilization/dls.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace gazestab::stab {

template <int N>
DlsResult dls_solve(const Eigen::Matrix<double, N, N>& J, const Eigen::Matrix<double, N, 1>& b,
                    const DlsParams& params, Eigen::Matrix<double, N, 1>& x) noexcept {
  DlsResult result;
  x.setZero();
  if (!J.allFinite() || !b.allFinite()) return result;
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
                                Eigen::Matrix<double, 3, 1>&) noexcept;
template DlsResult dls_solve<6>(const Eigen::Matrix<double, 6, 6>&,
                                const Eigen::Matrix<double, 6, 1>&, const DlsParams&,
                                Eigen::Matrix<double, 6, 1>&) noexcept;

}  // namespace gazestab::stab
