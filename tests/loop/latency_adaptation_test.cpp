// The sensing latency's online estimate in the loop (lockstep, simulated time): behind a USB
// converter that adds 15 ms ([sim.plant] imu_extra_latency_ms), Exp A's looped torso motion
// brings the model's L from the configured 5 ms to within 3 ms of the latency the loop sees
// within 20 s, and the stability guard then stays untripped (the 5 ms it starts from trips it
// once in the first second).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

constexpr double kStartS = 4.0;   // calibration at rest, then the torso moves
constexpr double kAdaptS = 20.0;  // the target: within 20 s of motion
constexpr double kJudgeS = 20.0;  // the guard watched this much longer
constexpr double kExtraLatencyS = 0.015;

/// The latency the loop sees, in the model's convention (a command reaching the boards to the
/// gyro sample the loop reads reflecting it, without the joint's dynamics): the boards' 1 ms
/// before a joint moves, the plant's 1 ms step the MTx samples from (the state at the step
/// before the sample), its processing, the frame's serial time, the converter, and the time the
/// frame waits for the loop's read (the MTx's grid against the loop's: fixed per seed) less its
// mean, half a cycle (the convention of model_sensing_latency_ms and gazestab identify).
double loop_latency_s(const sim::LockstepSim& sim) {
  const auto& imu = sim.head().imu();
  const auto& p = sim.head().params();
  const auto period = static_cast<std::int64_t>(std::llround(imu.sample_period_s() * 1e9));
  const std::int64_t sample_ns = imu.next_sample_ns() - period;  // a sample before the last read
  const std::int64_t hold_ns = sample_ns % 1'000'000;
  const auto serial_ns = static_cast<std::int64_t>(std::llround(
      1e9 * static_cast<double>(imu.frame_bytes() * p.serial_bits_per_byte) / p.serial_baud));
  const std::int64_t arrival_ns = sample_ns + imu.processing_latency_ns() + serial_ns +
                                  static_cast<std::int64_t>(std::llround(p.imu_extra_latency_s * 1e9));
  // The last read at or after the arrival: the loop's cycles are on sim.period_ns()'s grid.
  const std::int64_t wait_ns =
      ((sim.time_ns() - sim.period_ns() - arrival_ns) % period + period) % period;
  return 1e-9 * static_cast<double>(1'000'000 + hold_ns + imu.processing_latency_ns() + serial_ns +
                                    std::llround(p.imu_extra_latency_s * 1e9) + wait_ns -
                                    sim.period_ns() / 2);
}

TEST(LatencyAdaptation, ReachesTheLatencyTheLoopSeesWithin20sOfExpAAndTheGuardStaysQuiet) {
  app::Settings s = sim_settings();
  s.controller.estimation.source = est::Source::ifb;
  s.controller.stabilization.law = stab::Law::decoupled;
  s.sim.plant.imu_extra_latency_s = kExtraLatencyS;
  sim::TorsoScript script;
  script.self_motion = true;
  script.loop = true;
  script.start_delay_s = kStartS;
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 1, script);
  sim.run_until(kStartS + kAdaptS);

  const auto& estimator = sim.controller().estimator();
  const double truth_s = loop_latency_s(sim);
  const double configured_s = s.controller.estimation.model.sensing_latency_s;
  ASSERT_GT(truth_s - configured_s, 0.010) << "the converter's latency must matter for this test";
  EXPECT_NEAR(estimator.latency().latency_s(), truth_s, 0.003)
      << "measured " << estimator.latency().measured_s() << " correlation "
      << estimator.latency().correlation();
  // The internal model runs the estimate (offered at most 0.1 s ago).
  EXPECT_NEAR(estimator.model().params().sensing_latency_s, estimator.latency().latency_s(), 0.002);
  // Then the guard stays untripped: no limit cycle with the adapted latency. (The configured 5 ms
  // does trip it once, 0.45 s into the motion, before the estimate has its first 100 samples.)
  const std::uint32_t trips = estimator.status().guard.trips;
  sim.run_until(kStartS + kAdaptS + kJudgeS);
  EXPECT_EQ(estimator.status().guard.trips, trips);
  EXPECT_EQ(estimator.status().guard.state, est::GuardState::watching);
  std::printf("truth %.2f ms, estimate %.2f ms, guard trips during adaptation %u\n", 1e3 * truth_s,
              1e3 * estimator.latency().latency_s(), trips);
}

}  // namespace
}  // namespace gazestab::test
