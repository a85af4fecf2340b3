#include "identification/response_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/lti.hpp"

namespace gazestab::ident {
namespace {

constexpr int kMaxParams = ResponseParams::kCount + 1;  // + the position offset
using Normal = Eigen::Matrix<double, kMaxParams, kMaxParams>;
using Vector = Eigen::Matrix<double, kMaxParams, 1>;

/// The command's integral U(t) = int_{-inf}^t u, for increasing t (a moving index).
class CommandIntegral {
 public:
  explicit CommandIntegral(const std::vector<TimedValue>& command) : command_(command) {
    prefix_.resize(command.size() + 1, 0.0);
    for (std::size_t i = 1; i < command.size(); ++i) {
      prefix_[i] = prefix_[i - 1] + command[i - 1].value * (command[i].t_s - command[i - 1].t_s);
    }
  }
  double at(double t) {
    while (next_ < command_.size() && command_[next_].t_s <= t) ++next_;
    if (next_ == 0) return 0.0;
    const std::size_t i = next_ - 1;
    return prefix_[i] + command_[i].value * (t - command_[i].t_s);
  }

 private:
  const std::vector<TimedValue>& command_;
  std::vector<double> prefix_;
  std::size_t next_ = 0;
};

/// Position (or velocity) on the grid t_begin + k h, from rest at t_begin.
std::vector<double> grid_response(const ResponseData& data, const ResponseParams& p) {
  const double wn = 1.0 / p.natural_period_s;
  Eigen::Matrix3d A;
  A << 0, 1, 0, 0, 0, 1, 0, -wn * wn, -2.0 * p.damping * wn;
  const Eigen::Vector3d B(0, 0, p.gain * wn * wn);
  Eigen::Matrix3d Phi;
  Eigen::Vector3d Gamma;
  lti::zoh_discretize<3>(A, B, kGridStepS, Phi, Gamma);

  const auto steps = static_cast<std::size_t>(std::ceil((data.t_end_s - data.t_begin_s) / kGridStepS)) + 2;
  std::vector<double> out(steps);
  const int row = data.kind == Measured::position ? 0 : 1;
  CommandIntegral U(data.command);
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  double U_prev = U.at(data.t_begin_s - p.dead_time_s);
  for (std::size_t k = 0; k < steps; ++k) {
    out[k] = x(row);
    const double t_next = data.t_begin_s + static_cast<double>(k + 1) * kGridStepS;
    const double U_next = U.at(t_next - p.dead_time_s);
    x = (Phi * x + Gamma * ((U_next - U_prev) / kGridStepS)).eval();
    U_prev = U_next;
  }
  return out;
}

struct Evaluation {
  std::vector<double> model;  ///< without the offset
  double offset = 0.0;        ///< best offset for position data (the mean misfit), else 0
  double cost = 0.0;          ///< sum of squared residuals
};

Evaluation evaluate(const ResponseData& data, const ResponseParams& p, const double* offset) {
  Evaluation e;
  e.model = simulate_response(data, p, 0.0);
  if (data.kind == Measured::position) {
    if (offset != nullptr) {
      e.offset = *offset;
    } else {
      for (std::size_t i = 0; i < e.model.size(); ++i) e.offset += data.measured[i].value - e.model[i];
      e.offset /= static_cast<double>(e.model.size());
    }
  }
  for (std::size_t i = 0; i < e.model.size(); ++i) {
    const double r = data.measured[i].value - e.model[i] - e.offset;
    e.cost += r * r;
  }
  return e;
}

Eigen::Vector4d clamp(const Eigen::Vector4d& a, const ResponseBounds& b) {
  return a.cwiseMax(b.min.as_vector()).cwiseMin(b.max.as_vector());
}

/// The dead time that fits best with the other parameters at `start`.
double scan_dead_time(const ResponseData& data, ResponseParams p, const ResponseBounds& b) {
  constexpr double kStepS = 0.001;
  return grid_argmin(b.min.dead_time_s, b.max.dead_time_s, kStepS, p.dead_time_s, [&](double td) {
    p.dead_time_s = td;
    return evaluate(data, p, nullptr).cost;
  });
}

}  // namespace

ResidualStatistics residual_statistics(const std::vector<TimedValue>& measured, const std::vector<double>& model,
                                       double offset, double cost, int n_params) {
  const std::size_t N = measured.size();
  double signal = 0.0, num = 0.0, den = 0.0, previous = 0.0;
  for (std::size_t i = 0; i < N; ++i) {
    const double r = measured[i].value - model[i] - offset;
    den += r * r;
    if (i > 0) num += r * previous;
    previous = r;
    const double s = measured[i].value - offset;
    signal += s * s;
  }
  ResidualStatistics st;
  st.residual_rms = std::sqrt(cost / static_cast<double>(N));
  st.signal_rms = std::sqrt(signal / static_cast<double>(N));
  st.residual_correlation = den > 0.0 ? num / den : 0.0;
  const double rho = std::clamp(st.residual_correlation, 0.0, 0.98);
  st.sigma2 = cost / static_cast<double>(N - static_cast<std::size_t>(n_params));
  st.correlation_inflation = (1.0 + rho) / (1.0 - rho);
  return st;
}

double travel(const std::vector<TimedValue>& position) {
  double sum = 0.0;
  for (std::size_t i = 1; i < position.size(); ++i) sum += std::abs(position[i].value - position[i - 1].value);
  return sum;
}

std::vector<double> sample_grid(const std::vector<double>& grid, double t_begin_s,
                                const std::vector<TimedValue>& at, double offset) {
  std::vector<double> out;
  out.reserve(at.size());
  for (const auto& m : at) {
    const double s = std::max(0.0, (m.t_s - t_begin_s) / kGridStepS);
    const auto k = std::min(static_cast<std::size_t>(s), grid.size() - 2);
    const double f = s - static_cast<double>(k);
    out.push_back(offset + grid[k] + f * (grid[k + 1] - grid[k]));
  }
  return out;
}

std::vector<double> simulate_response(const ResponseData& data, const ResponseParams& p, double offset) {
  return sample_grid(grid_response(data, p), data.t_begin_s, data.measured, offset);
}

ResponseFit fit_response(const ResponseData& data, const ResponseParams& start, const ResponseBounds& bounds) {
  const bool position = data.kind == Measured::position;
  const int n_params = ResponseParams::kCount + (position ? 1 : 0);
  if (data.t_end_s <= data.t_begin_s || data.measured.size() < static_cast<std::size_t>(3 * n_params)) {
    throw std::invalid_argument("too few samples to fit a joint response");
  }
  const std::size_t N = data.measured.size();
  const Eigen::Vector4d kJacobianStep(1e-4, 2e-6, 1e-4, 2e-5);

  ResponseParams p = start;
  p.dead_time_s = scan_dead_time(data, start, bounds);
  Evaluation current = evaluate(data, p, nullptr);
  double offset = current.offset;
  current = evaluate(data, p, &offset);

  ResponseFit fit;
  double lambda = 1e-3;
  std::vector<Vector> J(N, Vector::Zero());
  Normal JtJ;
  for (fit.iterations = 0; fit.iterations < 100; ++fit.iterations) {
    // Jacobian of the model output (offset included: d/dp0 = 1).
    const Eigen::Vector4d a = p.as_vector();
    for (int j = 0; j < ResponseParams::kCount; ++j) {
      Eigen::Vector4d up = a, down = a;
      up(j) += kJacobianStep(j);
      down(j) -= kJacobianStep(j);
      const auto m_up = simulate_response(data, ResponseParams::from_vector(up), 0.0);
      const auto m_down = simulate_response(data, ResponseParams::from_vector(down), 0.0);
      for (std::size_t i = 0; i < N; ++i) J[i](j) = (m_up[i] - m_down[i]) / (2.0 * kJacobianStep(j));
    }
    JtJ.setZero();
    Vector Jtr = Vector::Zero();
    for (std::size_t i = 0; i < N; ++i) {
      if (position) J[i](ResponseParams::kCount) = 1.0;
      const double r = data.measured[i].value - current.model[i] - offset;
      Jtr += J[i] * r;
      JtJ += J[i] * J[i].transpose();
    }
    bool improved = false;
    double step_size = 0.0;
    for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
      Normal M = JtJ;
      for (int u = 0; u < n_params; ++u) M(u, u) *= 1.0 + lambda;
      Vector delta = Vector::Zero();
      delta.head(n_params) = M.topLeftCorner(n_params, n_params).ldlt().solve(Jtr.head(n_params));
      const ResponseParams q = ResponseParams::from_vector(clamp(a + delta.head<ResponseParams::kCount>(), bounds));
      const double q_offset = position ? offset + delta(ResponseParams::kCount) : 0.0;
      Evaluation e = evaluate(data, q, &q_offset);
      if (e.cost < current.cost) {
        step_size = (delta.head<ResponseParams::kCount>().cwiseAbs().cwiseQuotient(kJacobianStep)).maxCoeff();
        const double gain = (current.cost - e.cost) / current.cost;
        p = q;
        offset = q_offset;
        current = std::move(e);
        lambda = std::max(lambda / 3.0, 1e-9);
        improved = true;
        if (gain < 1e-8 || step_size < 1e-2) fit.converged = true;
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved) fit.converged = true;  // no step lowers the cost: a minimum
    if (fit.converged) break;
  }

  fit.params = p;
  fit.offset = offset;
  fit.samples = N;
  const ResidualStatistics st = residual_statistics(data.measured, current.model, offset, current.cost, n_params);
  fit.residual_rms = st.residual_rms;
  fit.signal_rms = st.signal_rms;
  fit.residual_correlation = st.residual_correlation;
  const Eigen::MatrixXd cov = JtJ.topLeftCorner(n_params, n_params).inverse() * st.sigma2 * st.correlation_inflation;
  fit.half_width_95 = ResponseParams::from_vector(
      1.96 * cov.diagonal().head<ResponseParams::kCount>().cwiseMax(0.0).cwiseSqrt());
  return fit;
}

}  // namespace gazestab::ident
