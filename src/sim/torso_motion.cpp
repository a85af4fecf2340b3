#include "sim/torso_motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gazestab::motion {

WaypointTorso::WaypointTorso(std::span<const TorsoDeg> waypoints, double speed_deg_s,
                             double pause_s, bool loop)
    : waypoints_(waypoints), speed_(speed_deg_s), pause_(pause_s), loop_(loop) {}

TorsoDeg WaypointTorso::command(double t_s, const TorsoDeg& q_deg) noexcept {
  TorsoDeg v{};
  if (finished_ || t_s < pause_until_) return v;
  const TorsoDeg& goal = waypoints_[leg_];
  double longest = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) longest = std::max(longest, std::abs(goal[i] - q_deg[i]));
  constexpr double kReachedDeg = 0.05;
  if (longest < kReachedDeg) {
    pause_until_ = t_s + pause_;
    if (++leg_ == waypoints_.size()) {
      leg_ = 0;
      finished_ = !loop_;
    }
    return v;
  }
  // All joints arrive together; the leading one runs at the profile speed, slowing down over
  // the last 0.1 s so it stops on the waypoint instead of oscillating around it.
  const double scale = std::min(speed_, longest / 0.1) / longest;
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = (goal[i] - q_deg[i]) * scale;
  return v;
}

double WaypointTorso::nominal_duration_s() const noexcept {
  TorsoDeg at{};
  double total = 0.0;
  for (const auto& goal : waypoints_) {
    double longest = 0.0;
    for (std::size_t i = 0; i < at.size(); ++i) longest = std::max(longest, std::abs(goal[i] - at[i]));
    total += longest / speed_ + pause_;
    at = goal;
  }
  return total;
}

RandomPush::RandomPush(std::uint64_t seed, double amplitude_deg, double f_min_hz, double f_max_hz) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> frequency(f_min_hz, f_max_hz);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  std::uniform_real_distribution<double> weight(0.5, 1.0);
  for (auto& joint : components_) {
    double sum = 0.0;
    for (auto& c : joint) {
      c.amplitude_deg = weight(rng);
      c.omega = 2.0 * std::numbers::pi * frequency(rng);
      c.phase = phase(rng);
      sum += c.amplitude_deg;
    }
    // The sum of |amplitudes| bounds the excursion, so the push never exceeds +-amplitude_deg.
    for (auto& c : joint) c.amplitude_deg *= amplitude_deg / sum;
  }
}

namespace {

/// Smoothstep fade-in over the first second, so the push starts from rest.
constexpr double kFadeS = 1.0;
double fade(double t) {
  const double x = std::clamp(t / kFadeS, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}
double fade_rate(double t) {
  const double x = std::clamp(t / kFadeS, 0.0, 1.0);
  return 6.0 * x * (1.0 - x) / kFadeS;
}

}  // namespace

TorsoDeg RandomPush::velocity(double t_s) const noexcept {
  TorsoDeg v{};
  for (std::size_t j = 0; j < v.size(); ++j) {
    double q = 0.0;
    double q_dot = 0.0;
    for (const auto& c : components_[j]) {
      q += c.amplitude_deg * std::sin(c.omega * t_s + c.phase);
      q_dot += c.amplitude_deg * c.omega * std::cos(c.omega * t_s + c.phase);
    }
    v[j] = fade_rate(t_s) * q + fade(t_s) * q_dot;
  }
  return v;
}

TorsoDeg RandomPush::position(double t_s) const noexcept {
  TorsoDeg q{};
  for (std::size_t j = 0; j < q.size(); ++j) {
    for (const auto& c : components_[j]) q[j] += c.amplitude_deg * std::sin(c.omega * t_s + c.phase);
    q[j] *= fade(t_s);
  }
  return q;
}

}  // namespace gazestab::motion
