#include "identification/torso_fit.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/lti.hpp"

namespace gazestab::ident {
namespace {

using Vector = Eigen::Vector4d;  // K, tau, Td, p0
using Normal = Eigen::Matrix4d;

/// The command index in force at t (the last received at or before t - Td), -1: none yet.
std::ptrdiff_t in_force(const std::vector<TorsoCommand>& c, double t) {
  const auto it = std::upper_bound(c.begin(), c.end(), t, [](double x, const TorsoCommand& k) { return x < k.t_s; });
  return (it - c.begin()) - 1;
}

/// Position on the grid t_begin + k h, p(t_begin) = 0, the joint moving steadily at the command
/// in force at t_begin.
std::vector<double> grid_position(const TorsoRecord& rec, const TorsoParams& p) {
  const auto& c = rec.command;
  const double h = kGridStepS;
  const double decay = std::exp(-h / p.time_constant_s);
  const auto steps = static_cast<std::size_t>(std::ceil((rec.t_end_s - rec.t_begin_s) / h)) + 2;
  std::ptrdiff_t i = in_force(c, rec.t_begin_s - p.dead_time_s);
  const auto k_of = [&](std::ptrdiff_t n) -> const TorsoCommand& { return c[static_cast<std::size_t>(n)]; };
  double r = i >= 0 ? k_of(i).velocity : 0.0;
  double y = p.gain * r, pos = 0.0;
  std::vector<double> out(steps);
  for (std::size_t k = 0; k < steps; ++k) {
    out[k] = pos;
    const double t0 = rec.t_begin_s + static_cast<double>(k) * h;
    // The step's mean reference, each command taking effect at its own time within the step.
    double t = t0, integral = 0.0;
    while (true) {
      const bool more = i + 1 < static_cast<std::ptrdiff_t>(c.size()) && k_of(i + 1).t_s + p.dead_time_s < t0 + h;
      const double until = more ? k_of(i + 1).t_s + p.dead_time_s : t0 + h;
      if (i >= 0 && until > t) integral += lti::ramp_mean(r, k_of(i).velocity, k_of(i).acceleration, until - t) * (until - t);
      t = std::max(t, until);
      if (!more) break;
      ++i;
    }
    const double u = p.gain * integral / h;
    pos += u * h + (y - u) * p.time_constant_s * (1.0 - decay);
    y = u + (y - u) * decay;
  }
  return out;
}

struct Evaluation {
  std::vector<double> model;  ///< without the offset
  double offset = 0.0;
  double cost = 0.0;
};

/// The model at `p`, with the offset given or (nullptr) the best one.
Evaluation evaluate(const TorsoRecord& rec, const TorsoParams& p, const double* offset) {
  Evaluation e{simulate_torso(rec, p, 0.0), 0.0, 0.0};
  const std::size_t n = e.model.size();
  if (offset != nullptr) {
    e.offset = *offset;
  } else {
    for (std::size_t i = 0; i < n; ++i) e.offset += rec.position[i].value - e.model[i];
    e.offset /= static_cast<double>(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double r = rec.position[i].value - e.model[i] - e.offset;
    e.cost += r * r;
  }
  return e;
}

double scan_dead_time(const TorsoRecord& rec, TorsoParams p, const TorsoBounds& b) {
  return grid_argmin(b.min.dead_time_s, b.max.dead_time_s, kGridStepS, p.dead_time_s, [&](double td) {
    p.dead_time_s = td;
    return evaluate(rec, p, nullptr).cost;
  });
}

/// Columns K, tau, Td, p0 of the model's Jacobian at p (model: its output there, no offset).
std::vector<Vector> jacobian(const TorsoRecord& rec, const TorsoParams& p, const std::vector<double>& model) {
  static constexpr std::array<double, 2> kStep{2e-5, 2e-5};  // tau, Td, s
  std::vector<Vector> J(model.size());
  for (std::size_t i = 0; i < model.size(); ++i) J[i] << model[i] / p.gain, 0.0, 0.0, 1.0;
  for (int j = 0; j < 2; ++j) {
    TorsoParams up = p, down = p;
    double& u = j == 0 ? up.time_constant_s : up.dead_time_s;
    double& d = j == 0 ? down.time_constant_s : down.dead_time_s;
    u += kStep[static_cast<std::size_t>(j)];
    d -= kStep[static_cast<std::size_t>(j)];
    const auto m_up = simulate_torso(rec, up, 0.0), m_down = simulate_torso(rec, down, 0.0);
    for (std::size_t i = 0; i < model.size(); ++i) J[i](j + 1) = (m_up[i] - m_down[i]) / (2.0 * kStep[static_cast<std::size_t>(j)]);
  }
  return J;
}

bool at_bound(double v, double lo, double hi) { return v <= lo + 1e-9 || v >= hi - 1e-9; }

}  // namespace

double settled_start(const std::vector<TorsoCommand>& command, double settle_s, double t_end_s) {
  std::size_t run = 0;  // the first command of the current run of one value
  for (std::size_t i = 1; i <= command.size(); ++i) {
    const bool changes = i == command.size() || command[i].velocity != command[run].velocity;
    if (!changes) continue;
    const double until = i == command.size() ? t_end_s : command[i].t_s;
    if (until - command[run].t_s >= settle_s) return command[run].t_s + settle_s;
    run = i;
  }
  return t_end_s;
}

std::vector<double> simulate_torso(const TorsoRecord& record, const TorsoParams& p, double offset) {
  return sample_grid(grid_position(record, p), record.t_begin_s, record.position, offset);
}

TorsoFit fit_torso(const TorsoRecord& rec, const TorsoParams& start, const TorsoBounds& bounds) {
  constexpr int kParams = 4;
  if (rec.t_end_s <= rec.t_begin_s || rec.position.size() < 3 * kParams) {
    throw std::invalid_argument("too few samples to fit a torso response");
  }
  const std::size_t N = rec.position.size();
  const Eigen::Vector3d lo = bounds.min.as_vector(), hi = bounds.max.as_vector();
  TorsoParams p = start;
  p.dead_time_s = scan_dead_time(rec, start, bounds);
  Evaluation current = evaluate(rec, p, nullptr);

  TorsoFit fit;
  double lambda = 1e-3;
  Normal JtJ;
  for (fit.iterations = 0; fit.iterations < 100; ++fit.iterations) {
    const auto J = jacobian(rec, p, current.model);
    JtJ.setZero();
    Vector Jtr = Vector::Zero();
    for (std::size_t i = 0; i < N; ++i) {
      Jtr += J[i] * (rec.position[i].value - current.model[i] - current.offset);
      JtJ += J[i] * J[i].transpose();
    }
    bool improved = false;
    for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
      Normal M = JtJ;
      M.diagonal() *= 1.0 + lambda;
      const Vector delta = M.ldlt().solve(Jtr);
      const TorsoParams q = TorsoParams::from_vector((p.as_vector() + delta.head<3>()).cwiseMax(lo).cwiseMin(hi));
      const double q_offset = current.offset + delta(3);
      Evaluation e = evaluate(rec, q, &q_offset);
      if (e.cost < current.cost) {
        const double gain = (current.cost - e.cost) / current.cost;
        const double step = std::max(std::abs(delta(1)), std::abs(delta(2)));
        p = q;
        current = std::move(e);
        lambda = std::max(lambda / 3.0, 1e-9);
        improved = true;
        fit.converged = gain < 1e-8 || step < 1e-7;
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved) fit.converged = true;  // no step lowers the cost: a minimum
    if (fit.converged) break;
  }

  fit.params = p;
  fit.offset = current.offset;
  fit.samples = N;
  const ResidualStatistics st = residual_statistics(rec.position, current.model, current.offset, current.cost, kParams);
  fit.residual_rms = st.residual_rms;
  fit.signal_rms = st.signal_rms;
  fit.residual_correlation = st.residual_correlation;
  const Normal cov = JtJ.inverse() * st.sigma2 * st.correlation_inflation;
  fit.half_width_95 = TorsoParams::from_vector(1.96 * cov.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt());
  return fit;
}

TorsoJointIdentification identify_torso_joint(TorsoRecord record, const TorsoParams& start) {
  TorsoJointIdentification id;
  record.t_begin_s = settled_start(record.command, kSettleS, record.t_end_s);
  std::erase_if(record.position, [&](const TimedValue& p) { return p.t_s < record.t_begin_s; });
  for (std::size_t i = 0; i < record.command.size(); ++i) {
    const auto& c = record.command[i];
    const double end = i + 1 < record.command.size() ? record.command[i + 1].t_s : record.t_end_s;
    if (end > record.t_begin_s) id.commanded_travel += std::abs(c.velocity) * (end - std::max(c.t_s, record.t_begin_s));
    if (i > 0 && c.t_s >= record.t_begin_s && std::abs(c.velocity - record.command[i - 1].velocity) >= kMinStepRadS) {
      ++id.command_steps;
    }
  }
  id.measured_travel = travel(record.position);
  id.excited = id.command_steps >= kMinSteps;
  if (id.excited) id.fit = fit_torso(record, start);
  return id;
}

std::vector<std::string> distrust(const std::string& name, const TorsoJointIdentification& id,
                                  const TrustLimits& limits, const TorsoBounds& bounds) {
  if (auto mismatch = travel_mismatch(name, id.measured_travel, id.commanded_travel, limits)) return {*mismatch};
  std::vector<std::string> why;
  const auto& f = id.fit;
  if (!f.converged) why.push_back(fmt::format("{}: the fit did not converge", name));
  if (f.relative_residual() > limits.max_relative_residual) {
    why.push_back(fmt::format("{}: the fit leaves {:.1f} % of the motion unexplained (allowed {:.0f} %)", name,
                              100 * f.relative_residual(), 100 * limits.max_relative_residual));
  }
  const Eigen::Vector3d v = f.params.as_vector(), lo = bounds.min.as_vector(), hi = bounds.max.as_vector();
  static constexpr std::array<const char*, 3> kNames{"gain", "time constant", "delay"};
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    if (at_bound(v(k), lo(k), hi(k))) why.push_back(fmt::format("{}: the fit's {} is at its search bound", name, kNames[i]));
  }
  return why;
}

}  // namespace gazestab::ident
