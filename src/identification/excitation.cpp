#include "identification/excitation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace gazestab::ident {
namespace {

constexpr std::array<double, 8> kPulseS{0.02, 0.04, 0.07, 0.1, 0.03, 0.06, 0.05, 0.08};
constexpr std::array<double, 6> kRestS{0.12, 0.2, 0.08, 0.16, 0.1, 0.24};

double whole_periods(double t, double period) { return std::max(1.0, std::round(t / period)) * period; }

}  // namespace

double Excitation::velocity_at(double t_s) const noexcept {
  double v = 0.0;
  for (const auto& c : command) {
    if (c.t_s > t_s) break;
    v = c.value;
  }
  return t_s < duration_s ? v : 0.0;
}

Excitation design_excitation(const ExcitationLimits& l) {
  const double shortest = whole_periods(kPulseS[0], l.command_period_s);
  const double lo = l.window_lo / kGainAllowance;
  const double hi = l.window_hi / kGainAllowance;
  if (!(l.velocity > 0.0) || hi - lo < l.velocity * shortest) {
    throw std::invalid_argument("the joint's window is too narrow for its excitation");
  }
  Excitation e;
  double t = kLeadRestS;
  double p = 0.0;
  double sign = hi >= -lo ? 1.0 : -1.0;  // toward the wider side first
  for (int k = 0; k < kPulses; ++k) {
    double T = whole_periods(kPulseS[static_cast<std::size_t>(k) % kPulseS.size()], l.command_period_s);
    // Alternate, unless the pulse would leave the window that way: then the side with more
    // room, the pulse shortened to fit.
    const double room_up = hi - p, room_down = p - lo;
    if ((sign > 0 ? room_up : room_down) < l.velocity * T) sign = room_up >= room_down ? 1.0 : -1.0;
    const double room = sign > 0 ? room_up : room_down;
    T = std::min(T, std::floor(room / (l.velocity * l.command_period_s) + 1e-9) * l.command_period_s);
    if (T < shortest) continue;
    e.command.push_back({t, sign * l.velocity});
    t += T;
    p += sign * l.velocity * T;
    e.planned_min = std::min(e.planned_min, p);
    e.planned_max = std::max(e.planned_max, p);
    e.command.push_back({t, 0.0});
    t += whole_periods(kRestS[static_cast<std::size_t>(k) % kRestS.size()], l.command_period_s);
    sign = -sign;
  }
  // Back to the start (to within one command period's travel).
  const double back = std::round(std::abs(p) / (l.velocity * l.command_period_s)) * l.command_period_s;
  if (back > 0.0) {
    e.command.push_back({t, p > 0 ? -l.velocity : l.velocity});
    t += back;
    e.command.push_back({t, 0.0});
  }
  e.duration_s = t + kTailRestS;
  return e;
}

}  // namespace gazestab::ident
