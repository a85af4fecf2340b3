// Synthetic records of a known joint, independent of the fit's own integration: the plant
// K e^{-Td s}/(Tw^2 s^2 + 2 zeta Tw s + 1) stepped exactly (zero-order hold) at 50 us with the
// dead time a whole number of those steps, the position by the trapezoid rule; encoders sampled
// with a phase and quantised to whole ticks, a gyro sampled later by its latency, with white noise.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "common/lti.hpp"
#include "identification/excitation.hpp"
#include "identification/joint_identification.hpp"

namespace gazestab::ident::test {

struct SyntheticPlant {
  ResponseParams truth{0.9, 0.019, 0.35, 0.033};
  double encoder_period_s = 0.005;
  double encoder_phase_s = 0.0013;
  double tick_rad = (M_PI / 180.0) / 11.375;  ///< the neck's encoder resolution
  double gyro_period_s = 0.01;
  double gyro_phase_s = 0.0037;
  double gyro_latency_s = 0.0123;
  double gyro_noise_rad_s = 0.7 * M_PI / 180.0;
  double gyro_gain = 1.0;  ///< the gyro's reading per true rate
  std::uint64_t seed = 7;
};

inline JointRecord synthetic_record(const SyntheticPlant& sp, const Excitation& e, double t0 = 0.5) {
  constexpr double h = 50e-6;
  const auto& p = sp.truth;
  Eigen::Matrix2d A, Phi;
  Eigen::Vector2d B, Gamma;
  const double wn = 1.0 / p.natural_period_s;
  A << 0, 1, -wn * wn, -2 * p.damping * wn;
  B << 0, p.gain * wn * wn;
  lti::zoh_discretize<2>(A, B, h, Phi, Gamma);
  const auto delay = static_cast<long>(std::lround(p.dead_time_s / h));
  JointRecord r;
  r.t_begin_s = t0;
  r.t_end_s = t0 + e.duration_s;
  for (const auto& c : e.command) r.command.push_back({t0 + c.t_s, c.value});
  std::vector<double> t_grid, q_grid, v_grid;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double q = 0.2;  // the start position, rad
  for (long k = 0; t0 + static_cast<double>(k) * h <= r.t_end_s + 0.1; ++k) {
    const double t = t0 + static_cast<double>(k) * h;
    t_grid.push_back(t);
    q_grid.push_back(q);
    v_grid.push_back(x(0));
    // The input held over [t, t + h): the command at its middle, dead time before.
    const double u = e.velocity_at(t - t0 + 0.5 * h - static_cast<double>(delay) * h);
    const double v0 = x(0);
    x = (Phi * x + Gamma * u).eval();
    q += 0.5 * (v0 + x(0)) * h;
  }
  auto at = [&](const std::vector<double>& g, double t) {
    const auto k = static_cast<std::size_t>(std::lround((t - t0) / h));
    return g[std::min(k, g.size() - 1)];
  };
  for (double t = t0 + sp.encoder_phase_s; t <= r.t_end_s; t += sp.encoder_period_s) {
    r.position.push_back({t, std::round(at(q_grid, t) / sp.tick_rad) * sp.tick_rad});
  }
  std::mt19937_64 rng(sp.seed);
  std::normal_distribution<double> noise(0.0, sp.gyro_noise_rad_s);
  for (double t = t0 + sp.gyro_phase_s; t + sp.gyro_latency_s <= r.t_end_s; t += sp.gyro_period_s) {
    r.gyro_rate.push_back({t + sp.gyro_latency_s, sp.gyro_gain * at(v_grid, t) + noise(rng)});
  }
  return r;
}

inline Excitation neck_excitation() {
  return design_excitation({50.0 * M_PI / 180.0, -5.0 * M_PI / 180.0, 5.0 * M_PI / 180.0, 0.005});
}

}  // namespace gazestab::ident::test
