// Fitting a joint's velocity response to recorded data: the commanded velocity (piecewise
// constant, from the times the commands were sent) in, a measured position (encoders) or velocity
// (the gyro along the joint's axis) out, at the measurements' own times. The model is the one the
// simulated plant and the controller's internal model share (common/lti.hpp):
//   y(s) = K e^{-Td s} / (Tw^2 s^2 + 2 zeta Tw s + 1) u(s),   position p = p0 + int y dt,
// integrated on a fine grid (kGridStepS) with each grid step's input the exact mean of the
// delayed command over the step, so the output is continuous in Td. Fitted by Levenberg-Marquardt
// (central-difference Jacobian) from a starting model; each parameter's confidence is the 95 %
// half-width of its Gauss-Newton standard error, inflated by the residuals' lag-1 correlation
// (coloured residuals carry less information than white ones). Start-up/offline code: it
// allocates, and never runs in the control loop.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <vector>

namespace gazestab::ident {

/// A value with its time, s (commands: when it was sent; measurements: when it was received).
struct TimedValue {
  double t_s = 0.0;
  double value = 0.0;
};

/// K, Tw (s), zeta, Td (s).
struct ResponseParams {
  double gain = 1.0;
  double natural_period_s = 0.016;
  double damping = 0.3;
  double dead_time_s = 0.02;

  static constexpr int kCount = 4;
  Eigen::Vector4d as_vector() const noexcept { return {gain, natural_period_s, damping, dead_time_s}; }
  static ResponseParams from_vector(const Eigen::Vector4d& a) noexcept { return {a(0), a(1), a(2), a(3)}; }
};

/// What is measured: the joint's position (an offset p0 is fitted with the model) or its velocity.
enum class Measured { position, velocity };

struct ResponseData {
  /// Piecewise constant: value i holds from t_s[i] to t_s[i + 1] (the last to t_end_s). Zero
  /// before the first. Sorted by time.
  std::vector<TimedValue> command;
  /// Samples in [t_begin_s, t_end_s], sorted by time.
  std::vector<TimedValue> measured;
  Measured kind = Measured::position;
  /// The joint is at rest at t_begin_s (no command in the preceding dead time and response).
  double t_begin_s = 0.0;
  double t_end_s = 0.0;
};

struct ResponseFit {
  ResponseParams params;
  ResponseParams half_width_95;   ///< confidence of each parameter, same units
  double offset = 0.0;            ///< fitted p0 (position data), else 0
  double residual_rms = 0.0;      ///< measured - model, the data's unit
  double signal_rms = 0.0;        ///< the measured motion: rms of (measured - p0) or of the velocity
  double residual_correlation = 0.0;  ///< lag-1 autocorrelation of the residuals
  std::size_t samples = 0;
  int iterations = 0;
  bool converged = false;
  /// residual_rms / signal_rms.
  double relative_residual() const noexcept { return signal_rms > 0.0 ? residual_rms / signal_rms : 1.0; }
};

/// Search box of the fit (a parameter at a bound is not trusted by the caller).
struct ResponseBounds {
  ResponseParams min{0.2, 0.002, 0.05, 0.0};
  ResponseParams max{2.0, 0.1, 2.0, 0.1};
};

/// The integration step of the model, s.
inline constexpr double kGridStepS = 0.25e-3;

/// The point of the grid lo, lo + step, ... <= hi where cost is least (the first on a tie;
/// `fallback` when no cost is below infinity): the delay fits' scan, whose cost has local minima
/// a command period apart that gradient steps do not leave.
template <class Cost>
double grid_argmin(double lo, double hi, double step, double fallback, Cost&& cost) {
  double best = fallback, best_cost = std::numeric_limits<double>::infinity();
  for (double x = lo; x <= hi + 1e-12; x += step) {
    const double c = cost(x);
    if (c < best_cost) {
      best_cost = c;
      best = x;
    }
  }
  return best;
}

/// What a least-squares fit of `n_params` leaves: the rms of measured - model - offset (its sum of
/// squares `cost`), of measured - offset, the residuals' lag-1 autocorrelation rho, and the
/// factors on (J^T J)^-1 that make the covariance: sigma^2 and (1 + rho) / (1 - rho), rho within
/// [0, 0.98] (correlated residuals carry less information than their count).
struct ResidualStatistics {
  double residual_rms = 0.0;
  double signal_rms = 0.0;
  double residual_correlation = 0.0;
  double sigma2 = 0.0;
  double correlation_inflation = 1.0;
};
ResidualStatistics residual_statistics(const std::vector<TimedValue>& measured, const std::vector<double>& model,
                                       double offset, double cost, int n_params);

/// The path a joint's recorded positions travelled, sum |q_i - q_{i-1}|.
double travel(const std::vector<TimedValue>& position);

/// A model output on the grid t_begin + k kGridStepS (at least 2 points), linearly interpolated
/// at `at`'s times, plus offset.
std::vector<double> sample_grid(const std::vector<double>& grid, double t_begin_s,
                                const std::vector<TimedValue>& at, double offset);

/// The model's output at each of data.measured's times.
std::vector<double> simulate_response(const ResponseData& data, const ResponseParams& p, double offset);

/// Fits K, Tw, zeta, Td (and p0 for position data) from `start`. Throws std::invalid_argument
/// when the data cannot be fitted at all (fewer samples than 3 x the parameters, an empty window).
ResponseFit fit_response(const ResponseData& data, const ResponseParams& start,
                         const ResponseBounds& bounds = {});

}  // namespace gazestab::ident
