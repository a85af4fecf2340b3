// Whether every component of a fixed-size Eigen expression is finite, from one check of their sum
// (finite only if they all are: an infinity or a NaN among them makes it infinite or NaN),
// component by component only when the sum is not finite (finite components may overflow it).
// The same answer as allFinite(), in a few instructions where that tests each component; always
// inlined (out of line, the call would cost what the sum saves).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace gazestab {

template <typename Derived>
EIGEN_ALWAYS_INLINE bool all_finite(const Eigen::MatrixBase<Derived>& m) noexcept {
  return std::isfinite(m.sum()) || m.allFinite();
}

}  // namespace gazestab
