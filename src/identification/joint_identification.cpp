#include "identification/joint_identification.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <numbers>

namespace gazestab::ident {
namespace {

/// The gyro lags the encoders by at most this (sample hold, serial line, a converter's timer).
constexpr double kMaxGyroLagS = 0.06;

double commanded(const JointRecord& r) {
  double sum = 0.0;
  for (std::size_t i = 0; i < r.command.size(); ++i) {
    const double end = i + 1 < r.command.size() ? r.command[i + 1].t_s : r.t_end_s;
    sum += std::abs(r.command[i].value) * (end - r.command[i].t_s);
  }
  return sum;
}

std::vector<Estimate> parameter(const JointIdentification& id, double ResponseParams::*member) {
  std::vector<Estimate> out{{id.encoders.params.*member, id.encoders.half_width_95.*member}};
  if (id.gyro) out.push_back({id.gyro->params.*member, id.gyro->half_width_95.*member});
  return out;
}

/// The joint's rate as its encoders show it: the velocity of the encoder fit on a 1 ms grid (the
/// encoders' own differences are quantised to a tick per 5 ms, 18 deg/s on the neck, and that
/// quantisation biases a cross-correlation by 2 ms: tests/identification).
std::vector<TimedValue> encoder_rate(const JointRecord& r, const ResponseParams& fitted) {
  ResponseData d{r.command, {}, Measured::velocity, r.t_begin_s, r.t_end_s};
  for (double t = r.t_begin_s; t <= r.t_end_s; t += 0.001) d.measured.push_back({t, 0.0});
  const auto v = simulate_response(d, fitted, 0.0);
  for (std::size_t i = 0; i < v.size(); ++i) d.measured[i].value = v[i];
  return d.measured;
}

bool at_bound(double v, double lo, double hi) { return v <= lo * (1 + 1e-6) || v >= hi * (1 - 1e-6); }

}  // namespace

Estimate combine(const std::vector<Estimate>& estimates) {
  double w_sum = 0.0, v_sum = 0.0;
  for (const auto& e : estimates) {
    const double w = 1.0 / std::max(e.half_width_95 * e.half_width_95, 1e-30);
    w_sum += w;
    v_sum += w * e.value;
  }
  return {v_sum / w_sum, 1.0 / std::sqrt(w_sum)};
}

JointIdentification identify_joint(const JointRecord& record, const ResponseParams& start) {
  JointIdentification id;
  ResponseData data{record.command, record.position, Measured::position, record.t_begin_s, record.t_end_s};
  id.encoders = fit_response(data, start);
  if (!record.gyro_rate.empty()) {
    data.measured = record.gyro_rate;
    data.kind = Measured::velocity;
    id.gyro = fit_response(data, id.encoders.params);
    id.latency = estimate_lag(record.gyro_rate, encoder_rate(record, id.encoders.params), 0.0, kMaxGyroLagS);
  }
  id.gain = combine(parameter(id, &ResponseParams::gain));
  id.natural_period_s = combine(parameter(id, &ResponseParams::natural_period_s));
  id.damping = combine(parameter(id, &ResponseParams::damping));
  id.dead_time_s = {id.encoders.params.dead_time_s, id.encoders.half_width_95.dead_time_s};
  id.commanded_travel = commanded(record);
  id.measured_travel = travel(record.position);
  return id;
}

std::optional<std::string> travel_mismatch(const std::string& name, double measured, double commanded,
                                           const TrustLimits& limits) {
  const double ratio = commanded > 0 ? measured / commanded : 0.0;
  if (ratio >= limits.min_travel_ratio && ratio <= limits.max_travel_ratio) return std::nullopt;
  return fmt::format("{}: the joint moved {:.2f} deg for {:.2f} deg commanded (ratio {:.2f}, allowed {}..{})",
                     name, measured * 180 / std::numbers::pi, commanded * 180 / std::numbers::pi, ratio,
                     limits.min_travel_ratio, limits.max_travel_ratio);
}

std::vector<std::string> distrust(const std::string& name, const JointIdentification& id,
                                  const TrustLimits& limits, const ResponseBounds& bounds) {
  if (auto mismatch = travel_mismatch(name, id.measured_travel, id.commanded_travel, limits)) return {*mismatch};
  std::vector<std::string> why;
  auto check_fit = [&](const char* what, const ResponseFit& f) {
    if (!f.converged) why.push_back(fmt::format("{}: the {} fit did not converge", name, what));
    if (f.relative_residual() > limits.max_relative_residual) {
      why.push_back(fmt::format("{}: the {} fit leaves {:.1f} % of the motion unexplained (allowed {:.0f} %)",
                                name, what, 100 * f.relative_residual(), 100 * limits.max_relative_residual));
    }
    const Eigen::Vector4d v = f.params.as_vector(), lo = bounds.min.as_vector(), hi = bounds.max.as_vector();
    static constexpr std::array<const char*, 4> kNames{"gain", "natural period", "damping", "dead time"};
    for (std::size_t i = 0; i < kNames.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      if (at_bound(v(k), lo(k), hi(k))) {
        why.push_back(fmt::format("{}: the {} fit's {} is at its search bound", name, what, kNames[i]));
      }
    }
  };
  check_fit("encoder", id.encoders);
  if (id.gyro) check_fit("gyro", *id.gyro);
  auto check_relative = [&](const char* what, const Estimate& e) {
    if (e.half_width_95 > limits.max_relative_half_width * std::abs(e.value)) {
      why.push_back(fmt::format("{}: {} {:.4g} +- {:.2g} (95 %) is not known to {:.0f} %", name, what,
                                e.value, e.half_width_95, 100 * limits.max_relative_half_width));
    }
  };
  check_relative("gain", id.gain);
  check_relative("natural period", id.natural_period_s);
  check_relative("damping", id.damping);
  if (id.dead_time_s.half_width_95 > limits.max_dead_time_half_width_s) {
    why.push_back(fmt::format("{}: dead time +- {:.1f} ms (95 %), more than {:.1f} ms", name,
                              1e3 * id.dead_time_s.half_width_95, 1e3 * limits.max_dead_time_half_width_s));
  }
  if (id.latency) {
    if (id.latency->half_width_95_s > limits.max_latency_half_width_s) {
      why.push_back(fmt::format("{}: gyro latency +- {:.1f} ms (95 %), more than {:.1f} ms", name,
                                1e3 * id.latency->half_width_95_s, 1e3 * limits.max_latency_half_width_s));
    }
    const double mismatch =
        id.gyro->params.dead_time_s - (id.encoders.params.dead_time_s + id.latency->lag_s);
    if (std::abs(mismatch) > limits.max_gyro_delay_mismatch_s) {
      why.push_back(fmt::format("{}: the gyro's delay {:.1f} ms is not the encoders' {:.1f} ms + the "
                                "latency {:.1f} ms (off by {:.1f} ms)", name,
                                1e3 * id.gyro->params.dead_time_s, 1e3 * id.encoders.params.dead_time_s,
                                1e3 * id.latency->lag_s, 1e3 * mismatch));
    }
  }
  return why;
}

}  // namespace gazestab::ident
