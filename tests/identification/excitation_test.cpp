#include "identification/excitation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace gazestab::ident {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// The planned position (unit gain) over the whole excitation.
std::vector<double> positions(const Excitation& e, double dt) {
  std::vector<double> p{0.0};
  for (double t = 0.0; t < e.duration_s; t += dt) p.push_back(p.back() + e.velocity_at(t + 0.5 * dt) * dt);
  return p;
}

TEST(Excitation, StaysInItsWindowWithRoomForTheGainAndReturnsToTheStart) {
  const ExcitationLimits limits{50 * kDeg, -5 * kDeg, 3 * kDeg, 0.005};
  const Excitation e = design_excitation(limits);
  const auto p = positions(e, 1e-4);
  for (const double x : p) {
    EXPECT_LE(x * kGainAllowance, limits.window_hi + 1e-9);
    EXPECT_GE(x * kGainAllowance, limits.window_lo - 1e-9);
  }
  EXPECT_NEAR(p.back(), 0.0, limits.velocity * limits.command_period_s);
  EXPECT_NEAR(e.planned_max * kGainAllowance, limits.window_hi, limits.velocity * limits.command_period_s * kGainAllowance);
}

TEST(Excitation, PulsesAreAtTheSpeedOnTheCommandGridFromRest) {
  const Excitation e = design_excitation({100 * kDeg, 0.0, 5 * kDeg, 0.005});  // vergence-like: one side
  int pulses = 0;
  for (std::size_t i = 0; i < e.command.size(); ++i) {
    const auto& c = e.command[i];
    EXPECT_LE(std::abs(c.value), 100 * kDeg + 1e-12);
    EXPECT_NEAR(std::remainder(c.t_s, 0.005), 0.0, 1e-9);
    if (c.value != 0.0) {
      ++pulses;
      EXPECT_EQ(i == 0 ? 0.0 : e.command[i - 1].value, 0.0) << "a pulse starts from rest";
    }
  }
  EXPECT_GE(pulses, kPulses / 2);
  EXPECT_GE(e.command.front().t_s, kLeadRestS - 1e-12);
  EXPECT_EQ(e.velocity_at(e.duration_s + 1.0), 0.0);
}

TEST(Excitation, RefusesAWindowTooNarrow) {
  EXPECT_THROW(design_excitation({50 * kDeg, -0.5 * kDeg, 0.5 * kDeg, 0.005}), std::invalid_argument);
  EXPECT_THROW(design_excitation({0.0, -5 * kDeg, 5 * kDeg, 0.005}), std::invalid_argument);
}

}  // namespace
}  // namespace gazestab::ident
