// Damped least squares for the small square Jacobians of the stabilizer (3x3 J_Nw and J_E,
// 6x6 J_NE): x = J^T (J J^T + lambda^2 I)^-1 b, through a fixed-size SVD (a 3x3 J far enough from
// singular for no damping: its inverse, the SVD skipped).
#pragma once

#include <Eigen/Core>

namespace gazestab::stab {

struct DlsParams {
  // Settings keys, units, ranges and defaults: settings schema, [stabilization] dls_*.
  /// Damping starts when the smallest singular value drops below this (units of J: m/rad for
  /// translational rows, rad/rad for rotational; for the mixed J_NE, the smallest of both).
  /// The default damps the neck and the eyes counter-rotating (which barely moves x_fp: J_NE's
  /// smallest singular direction) in the full law and leaves the decoupled law's 3x3 solves
  /// undamped (the singular values measured: docs/results.md, section "Design measurements
  /// behind the defaults").
  double sigma_threshold = 0.1;
  /// Damping at sigma = 0, lambda^2 = lambda_max^2 (1 - (sigma_min/threshold)^2) below the
  /// threshold (Nakamura & Hanafusa / Chiaverini). Bounds |x| <= |b| / (2 lambda_max); > 0.
  double lambda_max = 0.1;
};

struct DlsResult {
  double sigma_min = 0.0;  ///< smallest singular value of J (NaN: not asked for, SigmaMin::skipped)
  double lambda = 0.0;     ///< damping used (0: the exact inverse)
};

/// Whether a solve reports sigma_min where it does not need it itself: an undamped 3x3 solve
/// (the inverse) gets it from an eigen-decomposition of J^T J that costs more than the solve.
enum class SigmaMin : bool { skipped, reported };

/// Solves J x = b in the damped least-squares sense, x = sum_i sigma_i/(sigma_i^2 + lambda^2)
/// v_i u_i^T b. Fixed size (N = 3 or 6), no heap.
/// \param[in]  J  N x N.   \param[in] b  N.   \param[out] x  N (zero if J or b is not finite).
template <int N>
DlsResult dls_solve(const Eigen::Matrix<double, N, N>& J, const Eigen::Matrix<double, N, 1>& b,
                    const DlsParams& params, Eigen::Matrix<double, N, 1>& x,
                    SigmaMin sigma_min = SigmaMin::reported) noexcept;

extern template DlsResult dls_solve<3>(const Eigen::Matrix<double, 3, 3>&,
                                       const Eigen::Matrix<double, 3, 1>&, const DlsParams&,
                                       Eigen::Matrix<double, 3, 1>&, SigmaMin) noexcept;
extern template DlsResult dls_solve<6>(const Eigen::Matrix<double, 6, 6>&,
                                       const Eigen::Matrix<double, 6, 1>&, const DlsParams&,
                                       Eigen::Matrix<double, 6, 1>&, SigmaMin) noexcept;

}  // namespace gazestab::stab
