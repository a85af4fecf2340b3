// The stability guard in the loop: a controller whose internal model has the neck's natural
// period 30 % long shakes the head in a limit cycle at the velocity limit during Exp A's motion;
// with the guard it trips within 0.5 s of the onset, falls back to the robust mode and the neck
// settles to the speeds a right model needs. Without the guard the same run oscillates to its
// end (the test can fail).
// (Tw 30 % short and Td +-10 ms trip the guard too, measured with gazestab-slip; their limit
// cycles are smaller, the neck below 35-46 deg/s, so a bound on its speed cannot tell them.)
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <vector>

#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

using est::Source;

constexpr std::uint64_t kSeed = 1;
constexpr double kEndS = 14.0;        // Exp A: rest (calibration) until 4 s, then the torso's legs
constexpr double kRetryS = 100.0;     // no retry inside the run: the robust mode is what is judged
constexpr double kSettleS = 1.0;      // after a trip: the limit cycle dies out, the leg is caught up
constexpr double kRadToDeg = 180.0 / M_PI;

/// The model's neck natural period, 30 % longer than the plant's 16 ms.
constexpr double kWrongNaturalPeriodS = 0.0208;

struct Trace {
  std::vector<double> t_s;
  std::vector<double> neck_speed_deg_s;  ///< the plant's fastest neck joint, true velocity
  double trip_s = -1.0;                  ///< the first trip, simulated s; < 0: none
  double open_loop_s = -1.0;             ///< when the guard opened the loop; < 0: never
  est::GuardStatus guard{};
  Source source = Source::none;          ///< the active source at the end
};

app::Settings settings(Source source, bool wrong_model, bool guard) {
  auto s = sim_settings();
  s.controller.estimation.source = source;
  s.controller.stabilization.law = stab::Law::decoupled;
  s.controller.estimation.guard.enabled = guard;
  s.controller.estimation.guard.retry_after_s = kRetryS;
  s.controller.estimation.adaptation.enabled = false;  // it would correct the model the guard must catch
  s.controller.estimation.latency.enabled = false;     // likewise
  if (wrong_model) s.controller.estimation.model.neck_natural_period_s = kWrongNaturalPeriodS;
  return s;
}

Trace run(const app::Settings& s) {
  sim::TorsoScript script;
  script.self_motion = true;
  script.loop = false;
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), kSeed, script);
  Trace out;
  while (sim.time_s() < kEndS) {
    const auto& report = sim.step();
    out.t_s.push_back(sim.time_s());
    const double neck_speed = sim.head().qdot().segment<3>(kNumTorsoJoints).cwiseAbs().maxCoeff();
    out.neck_speed_deg_s.push_back(neck_speed * kRadToDeg);
    if (out.trip_s < 0.0 && report.guard.trips > 0) out.trip_s = sim.time_s();
    if (out.open_loop_s < 0.0 && report.guard.state == est::GuardState::open_loop) {
      out.open_loop_s = sim.time_s();
    }
    out.guard = report.guard;
    out.source = report.source;
  }
  return out;
}

double peak_after(const Trace& r, double t0) {
  double peak = 0.0;
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    if (r.t_s[k] >= t0) peak = std::max(peak, r.neck_speed_deg_s[k]);
  }
  return peak;
}

/// The onset of the limit cycle: the first time the neck moves faster than it ever does over
/// the whole run with the right model (`bound_deg_s`).
double onset(const Trace& r, double bound_deg_s) {
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    if (r.neck_speed_deg_s[k] > bound_deg_s) return r.t_s[k];
  }
  return -1.0;
}

class GuardedWrongModel : public ::testing::TestWithParam<Source> {};

TEST_P(GuardedWrongModel, TripsWithinHalfASecondAndTheNeckSettles) {
  const Source source = GetParam();
  const Trace matched = run(settings(source, false, true));
  const Trace unguarded = run(settings(source, true, false));
  const Trace guarded = run(settings(source, true, true));
  ASSERT_EQ(matched.trip_s, -1.0) << "the guard tripped with the right model";

  // The onset: the first time the neck moves faster than the right model ever makes it over the
  // whole run (the torso's legs at 20 deg/s, each leg's start included), with 10 % to spare.
  const double matched_peak = peak_after(matched, 0.0);
  const double onset_s = onset(unguarded, 1.1 * matched_peak);
  ASSERT_GT(onset_s, 0.0) << "without the guard the head did not oscillate (peak "
                          << peak_after(unguarded, 0.0) << " deg/s, right model " << matched_peak
                          << ")";
  // The bound once the guard has fallen back: 1.5 x the right model's peak. The robust mode
  // with a wrong model follows the legs' starts with larger transients, and the bound stays far
  // below the limit cycle's 55-57 deg/s (the plant overshoots the 50 deg/s command), which the
  // run without the guard reaches over the same interval.
  const double bound = 1.5 * matched_peak;
  ASSERT_LT(bound, 50.0);
  ASSERT_GT(guarded.trip_s, 0.0) << "the guard did not trip";
  EXPECT_LE(guarded.trip_s, onset_s + 0.5) << "onset " << onset_s << " s";
  EXPECT_EQ(guarded.guard.trips, 1u);
  EXPECT_EQ(guarded.guard.state, est::GuardState::fallen_back);
  EXPECT_EQ(guarded.guard.horizon_scale, 0.0);
  const double settled_s = guarded.trip_s + kSettleS;
  EXPECT_LE(peak_after(guarded, settled_s), bound)
      << "trip at " << guarded.trip_s << " s, onset " << onset_s << " s";
  EXPECT_GT(peak_after(unguarded, settled_s), bound);
}

INSTANTIATE_TEST_SUITE_P(TwThirtyPercentLong, GuardedWrongModel,
                         ::testing::Values(Source::ifb, Source::fused),
                         [](const auto& param_info) { return std::string(est::to_string(param_info.param)); });

// A plant the robust mode cannot hold either (drawn by --plant-spread 0.3: the neck 17 % stronger
// and 26 % slower, the gyro 19.5 ms later): the limit cycle outlives the fall-back and the guard
// opens the loop (kFF, the IMU fall-back source), after which the neck stays below the bound.
app::Settings far_plant(bool guard) {
  auto s = settings(Source::ifb, false, guard);
  s.sim.plant.neck.gain = 1.172;
  s.sim.plant.neck.Tw_s = 0.0201;
  s.sim.plant.neck.zeta = 0.292;
  s.sim.plant.neck.dead_time_s = 0.0304;
  s.sim.plant.imu_extra_latency_s = 0.0195;
  return s;
}

TEST(GuardedFarPlant, ALimitCycleInTheRobustModeOpensTheLoop) {
  const double bound = 1.5 * peak_after(run(settings(Source::ifb, false, true)), 0.0);
  const Trace unguarded = run(far_plant(false));
  const Trace guarded = run(far_plant(true));
  ASSERT_GT(guarded.open_loop_s, 0.0) << "trips " << guarded.guard.trips;
  EXPECT_EQ(guarded.guard.trips, 2u);
  EXPECT_EQ(guarded.source, Source::kff);
  const double settled_s = guarded.open_loop_s + kSettleS;
  EXPECT_LE(peak_after(guarded, settled_s), bound) << "opened at " << guarded.open_loop_s << " s";
  EXPECT_GT(peak_after(unguarded, settled_s), bound);
}

// The same plant with the latency adaptation: the trips judged the configured 5 ms, and once
// the estimate has settled near the gyro's 20 ms more the guard retries at once (the loop had
// been opened for good before).
TEST(GuardedFarPlant, ALatencySettledSinceATripRetriesIt) {
  auto s = far_plant(true);
  s.controller.estimation.latency.enabled = true;
  const Trace guarded = run(s);
  EXPECT_GT(guarded.guard.trips, 0u);
  EXPECT_GE(guarded.guard.rearms, 1u) << "trips " << guarded.guard.trips << " state "
                                      << est::to_string(guarded.guard.state);
}

}  // namespace
}  // namespace gazestab::test
