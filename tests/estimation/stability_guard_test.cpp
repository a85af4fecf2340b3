// The stability guard's monitor on synthetic neck commands: a limit cycle at the velocity limit
// trips it, large smooth commands and small fast noise do not; the retries shorten the horizon
// and end in the robust mode; a limit cycle the robust mode keeps opens the loop; a latency that
// has since settled elsewhere retries a trip at once.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "estimation/stability_guard.hpp"

namespace gazestab::est {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDt = 0.01;  // the loop's 100 Hz

/// A triangle wave of the given peak (rad/s) and frequency at time t: the acceleration-limited
/// limit cycle the neck shows with a wrong model (1000 deg/s^2 between +-peak).
double triangle(double peak, double hz, double t) {
  const double phase = std::fmod(t * hz, 1.0);
  return peak * (phase < 0.5 ? 4.0 * phase - 1.0 : 3.0 - 4.0 * phase);
}

/// Feeds u(t) on one joint (the others still) for `seconds` from t0. \return the time of the
/// first trip after t0, or a negative number.
double first_trip(StabilityGuard& guard, const std::function<double(double)>& u, double seconds,
                  double t0 = 0.0) {
  const std::uint32_t trips = guard.status().trips;
  for (double t = t0; t < t0 + seconds; t += kDt) {
    guard.update(Eigen::Vector3d(0.0, u(t), 0.0), kDt);
    if (guard.status().trips != trips) return t;
  }
  return -1.0;
}

TEST(StabilityGuard, LimitCycleAtTheVelocityLimitTripsWithinHalfASecond) {
  StabilityGuard guard;
  // 8 Hz at +-50 deg/s: 100 deg/s per half period of 62 ms, 1600 deg/s^2.
  const double t = first_trip(guard, [](double time) { return triangle(50 * kDeg, 8.0, time); }, 5.0);
  ASSERT_GE(t, 0.0);
  EXPECT_LE(t, 0.5);
  EXPECT_EQ(guard.status().state, GuardState::fallen_back);
  EXPECT_EQ(guard.status().horizon_scale, 0.0);
  EXPECT_EQ(guard.status().trips, 1u);
}

TEST(StabilityGuard, SmallFastLimitCycleAboveTheSwingTrips) {
  StabilityGuard guard;
  // The model's Tw 30 % short: about 17 Hz, 30 deg/s peak to peak.
  EXPECT_GE(first_trip(guard, [](double time) { return triangle(15 * kDeg, 17.0, time); }, 5.0), 0.0);
}

TEST(StabilityGuard, LargeSmoothCommandDoesNotTrip) {
  StabilityGuard guard;
  // The fastest push Exp B has (2 Hz) at the velocity limit, on top of a torso-following ramp.
  const auto push = [](double time) { return 50 * kDeg * std::sin(2 * std::numbers::pi * 2.0 * time); };
  EXPECT_LT(first_trip(guard, push, 30.0), 0.0);
  // A sweep through the velocity range and back, as the torso's legs ask.
  const auto legs = [](double time) { return triangle(50 * kDeg, 0.5, time); };
  EXPECT_LT(first_trip(guard, legs, 30.0), 0.0);
  EXPECT_EQ(guard.status().state, GuardState::watching);
  EXPECT_EQ(guard.status().horizon_scale, 1.0);
}

TEST(StabilityGuard, OscillationBelowTheSwingDoesNotTrip) {
  StabilityGuard guard;
  // Gyro noise through the loop: fast but +-8 deg/s (16 deg/s peak to peak < the 20 deg/s swing).
  EXPECT_LT(first_trip(guard, [](double time) { return triangle(8 * kDeg, 20.0, time); }, 10.0), 0.0);
}

TEST(StabilityGuard, RetriesWithAShorterHorizonThenStaysRobust) {
  StabilityGuardParams p;
  p.retry_after_s = 2.0;
  p.max_retries = 2;
  StabilityGuard guard(p);
  const auto limit_cycle = [](double time) { return triangle(50 * kDeg, 8.0, time); };
  double t = first_trip(guard, limit_cycle, 5.0);
  ASSERT_GE(t, 0.0);
  const int retry_cycles = static_cast<int>(std::lround(p.retry_after_s / kDt));
  const auto hold_still = [&](int cycles) {
    for (int i = 0; i < cycles; ++i) guard.update(Eigen::Vector3d::Zero(), kDt);
    t += cycles * kDt;
  };
  for (const double scale : {0.25, 0.0625}) {
    hold_still(retry_cycles - 2);  // robust until the retry time
    EXPECT_EQ(guard.status().state, GuardState::fallen_back);
    EXPECT_EQ(guard.status().horizon_scale, 0.0);
    hold_still(4);
    EXPECT_EQ(guard.status().state, GuardState::watching);
    EXPECT_DOUBLE_EQ(guard.status().horizon_scale, scale);
    t = first_trip(guard, limit_cycle, 5.0, t);
    ASSERT_GE(t, 0.0);
  }
  EXPECT_EQ(guard.status().state, GuardState::locked);
  EXPECT_EQ(guard.status().trips, 3u);
  EXPECT_EQ(guard.status().retries, 2u);
  for (int i = 0; i < 1000; ++i) guard.update(Eigen::Vector3d::Zero(), kDt);
  EXPECT_EQ(guard.status().horizon_scale, 0.0);

  guard.reset();
  EXPECT_EQ(guard.status().state, GuardState::watching);
  EXPECT_EQ(guard.status().trips, 0u);
  EXPECT_EQ(guard.status().horizon_scale, 1.0);
}

TEST(StabilityGuard, ARetryIsWatchedWithHalfTheSwing) {
  StabilityGuardParams p;
  p.retry_after_s = 1.0;
  StabilityGuard guard(p);
  // 14 deg/s peak to peak at 8 Hz: below the swing S, above S / 2.
  const auto small = [](double time) { return triangle(7 * kDeg, 8.0, time); };
  EXPECT_LT(first_trip(guard, small, 5.0), 0.0);
  const double t = first_trip(guard, [](double time) { return triangle(50 * kDeg, 8.0, time); }, 5.0);
  ASSERT_GE(t, 0.0);
  for (int i = 0; i < 101; ++i) guard.update(Eigen::Vector3d::Zero(), kDt);
  ASSERT_EQ(guard.status().retries, 1u);
  EXPECT_GE(first_trip(guard, small, 5.0, t + 1.01), 0.0);
  EXPECT_EQ(guard.status().trips, 2u);
}

TEST(StabilityGuard, ALimitCycleThatOutlivesTheRobustModeOpensTheLoop) {
  StabilityGuard guard;
  const auto limit_cycle = [](double time) { return triangle(50 * kDeg, 8.0, time); };
  const double t = first_trip(guard, limit_cycle, 5.0);
  ASSERT_GE(t, 0.0);
  ASSERT_EQ(guard.status().state, GuardState::fallen_back);
  // Not within the window after the trip (the tripped cycle dies out then), within 0.5 s after.
  const double opened = first_trip(guard, limit_cycle, 5.0, t + kDt);
  EXPECT_GT(opened, t + guard.params().window_s);
  EXPECT_LE(opened, t + guard.params().window_s + 0.5);
  EXPECT_EQ(guard.status().trips, 2u);
  EXPECT_EQ(guard.status().state, GuardState::open_loop);
  EXPECT_EQ(guard.status().horizon_scale, 0.0);
}

TEST(StabilityGuard, ALatencySettledElsewhereRetriesATripAtOnce) {
  StabilityGuard guard;
  guard.set_model_latency(0.005, false);
  const auto limit_cycle = [](double time) { return triangle(50 * kDeg, 8.0, time); };
  const double t = first_trip(guard, limit_cycle, 5.0);
  ASSERT_GE(t, 0.0);
  ASSERT_EQ(guard.status().state, GuardState::fallen_back);
  // Still moving (at its rate limit), or settled too close to the trip's: no retry.
  guard.set_model_latency(0.0145, false);
  guard.set_model_latency(0.005 + 0.9 * StabilityGuard::kRearmLatencyS, true);
  EXPECT_EQ(guard.status().state, GuardState::fallen_back);
  EXPECT_EQ(guard.status().retries, 0u);
  // The robust mode's own limit cycle opens the loop; the latency then settles at 14.5 ms.
  ASSERT_GE(first_trip(guard, limit_cycle, 5.0, t + kDt), 0.0);
  ASSERT_EQ(guard.status().state, GuardState::open_loop);
  guard.set_model_latency(0.0145, true);
  EXPECT_EQ(guard.status().state, GuardState::watching);
  EXPECT_DOUBLE_EQ(guard.status().horizon_scale, StabilityGuard::kRetryHorizonFactor);
  EXPECT_EQ(guard.status().retries, 1u);
  EXPECT_EQ(guard.status().rearms, 1u);
  // Watched as any retry: the limit cycle trips it back to the robust mode.
  EXPECT_GE(first_trip(guard, limit_cycle, 5.0, t + 2.0), 0.0);
  EXPECT_EQ(guard.status().state, GuardState::fallen_back);
}

TEST(StabilityGuard, EarlyRetriesForAMovedLatencyAreBounded) {
  StabilityGuardParams p;
  p.max_retries = 10;
  StabilityGuard guard(p);
  const auto limit_cycle = [](double time) { return triangle(50 * kDeg, 8.0, time); };
  double t = 0.0;
  double latency_s = 0.005;
  guard.set_model_latency(latency_s, true);
  for (int k = 0; k <= StabilityGuard::kMaxRearms; ++k) {
    t = first_trip(guard, limit_cycle, 5.0, t + kDt);
    ASSERT_GE(t, 0.0);
    latency_s += 2.0 * StabilityGuard::kRearmLatencyS;
    guard.set_model_latency(latency_s, true);
  }
  EXPECT_EQ(guard.status().rearms, static_cast<std::uint32_t>(StabilityGuard::kMaxRearms));
  EXPECT_EQ(guard.status().state, GuardState::fallen_back);
  guard.reset();
  EXPECT_EQ(guard.status().rearms, 0u);
}

TEST(StabilityGuard, DisabledNeverTrips) {
  StabilityGuardParams p;
  p.enabled = false;
  StabilityGuard guard(p);
  EXPECT_LT(first_trip(guard, [](double time) { return triangle(50 * kDeg, 8.0, time); }, 5.0), 0.0);
  EXPECT_EQ(guard.status().state, GuardState::off);
  EXPECT_EQ(guard.status().horizon_scale, 1.0);
}

TEST(StabilityGuard, NonFiniteCommandsAndBadPeriodsChangeNothing) {
  StabilityGuard guard;
  const double nan = std::nan("");
  for (double t = 0.0; t < 2.0; t += kDt) {
    guard.update(Eigen::Vector3d(nan, triangle(50 * kDeg, 8.0, t), nan), 0.0);
    guard.update(Eigen::Vector3d::Constant(nan), kDt);
  }
  EXPECT_EQ(guard.status().trips, 0u);
  EXPECT_EQ(guard.status().state, GuardState::watching);
}

}  // namespace
}  // namespace gazestab::est
