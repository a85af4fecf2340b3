// The delay between two records of one motion: the gyro's rate along a joint's axis lags the
// rate derived from the joint's encoders by the gyro's sensing latency (sampling, processing, the
// serial line and whatever converter follows). Found by cross-correlation: the lag tau that best
// fits  lagging(t) = a leading(t - tau)  (least squares in a, leading interpolated linearly),
// scanned on a fine grid and refined by a parabola through the best three; the 95 % confidence
// is the profile-likelihood interval (where the residual sum rises by 3.84 sigma^2, sigma^2 the
// residual variance at the best lag, inflated by the residuals' lag-1 correlation). Offline code.
#pragma once

#include <vector>

#include "identification/response_fit.hpp"

namespace gazestab::ident {

struct LagEstimate {
  double lag_s = 0.0;
  double half_width_95_s = 0.0;
  double scale = 0.0;        ///< a: the lagging record's gain over the leading one
  double correlation = 0.0;  ///< normalised cross-correlation at the lag
  std::size_t samples = 0;
};

/// The rate from successive positions (differences, stamped at the midpoints).
std::vector<TimedValue> differentiate(const std::vector<TimedValue>& position);

/// Lag of `lagging` behind `leading`, searched in [min_lag_s, max_lag_s]. Throws
/// std::invalid_argument when no lag has samples of both records to compare.
LagEstimate estimate_lag(const std::vector<TimedValue>& lagging, const std::vector<TimedValue>& leading,
                         double min_lag_s, double max_lag_s);

}  // namespace gazestab::ident
