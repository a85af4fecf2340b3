// The loop in lockstep with the in-process simulated head (simulated time, deterministic).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

using est::Source;
using stab::Law;

// Exp A's first legs (torso yaw, then pitch) start after the 4 s calibration at rest.
constexpr double kMotionStart = 4.5;
constexpr double kMotionEnd = 11.0;

sim::TorsoScript self_motion() {
  sim::TorsoScript script;
  script.self_motion = true;
  return script;
}

app::Settings with(Source source, Law law) {
  auto s = sim_settings();
  s.controller.estimation.source = source;
  s.controller.stabilization.law = law;
  return s;
}

TEST(Lockstep, ReachesRunningAfterImuConfigurationAndCalibration) {
  const auto s = with(Source::fused, Law::decoupled);
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 3, self_motion());
  sim.run_until(4.0);
  EXPECT_TRUE(sim.controller().imu_configurator().done());
  EXPECT_EQ(sim.controller().phase(), loop::Phase::running);
  EXPECT_EQ(sim.controller().report().safe, loop::SafeReason::none);
}

struct Condition {
  Source source;
  Law law;
  double max_ratio;  ///< residual slip / baseline slip must stay below this
};

class Compensation : public ::testing::TestWithParam<Condition> {};

TEST_P(Compensation, OpposesTorsoMotion) {
  const auto c = GetParam();
  const auto baseline = measure_slip(with(Source::none, Law::decoupled), self_motion(),
                                     kMotionStart, kMotionEnd);
  const auto compensated = measure_slip(with(c.source, c.law), self_motion(), kMotionStart, kMotionEnd);
  ASSERT_GT(baseline.mean_deg_s, 5.0);  // the torso really moved the cameras
  EXPECT_LT(compensated.mean_deg_s, c.max_ratio * baseline.mean_deg_s)
      << "baseline " << baseline.mean_deg_s << " deg/s, compensated " << compensated.mean_deg_s;
}

INSTANTIATE_TEST_SUITE_P(
    EveryMode, Compensation,
    ::testing::Values(Condition{Source::kff, Law::decoupled, 0.3}, Condition{Source::kff, Law::eyes_only, 0.9},
                      Condition{Source::kff, Law::full, 0.3}, Condition{Source::ifb, Law::decoupled, 0.6},
                      Condition{Source::ifb, Law::full, 0.6},
                      Condition{Source::ifb, Law::eyes_only, 0.9}, Condition{Source::fused, Law::decoupled, 0.3},
                      Condition{Source::fused, Law::eyes_only, 0.9}),
    [](const auto& param_info) {
      return fmt::format("{}_{}", est::to_string(param_info.param.source),
                         stab::to_string(param_info.param.law));
    });

// The internal model assumes 5 ms of sensing latency; the ideal plant's gyro has none. An
// over-estimate is the dangerous direction (the model subtracts our own neck's rotation too
// late, and that error feeds back through the neck): with the former 10 ms default, iFB and
// fused with the neck oscillated here (Exp A: -172 % / -204 %).
TEST(Lockstep, InternalModelStaysStableWithoutImuLatency) {
  for (const Source source : {Source::ifb, Source::fused}) {
    auto baseline_settings = with(Source::none, Law::decoupled);
    auto s = with(source, Law::decoupled);
    baseline_settings.sim.ideal = true;
    s.sim.ideal = true;
    const auto baseline = measure_slip(baseline_settings, self_motion(), kMotionStart, kMotionEnd);
    const auto compensated = measure_slip(s, self_motion(), kMotionStart, kMotionEnd);
    EXPECT_LT(compensated.mean_deg_s, 0.3 * baseline.mean_deg_s)
        << est::to_string(source) << ": baseline " << baseline.mean_deg_s << " deg/s, compensated "
        << compensated.mean_deg_s;
  }
}

TEST(Lockstep, DecoupledAndFullAgreeDuringTorsoYaw) {
  // The first leg of Exp A is a pure torso yaw, where eq 15 and eq 16 give the same command
  // (the paper's kFF and undamped eq 15: the default damping of 0.1 trades this equality for
  // robustness, and the eye law of eq 16 takes the neck's modelled motion by default).
  auto run = [](Law law) {
    auto s = with(Source::kff, law);
    s.controller.estimation.kff_own_motion_model = false;
    s.controller.stabilization.dls.sigma_threshold = 0.02;
    s.controller.stabilization.dls.lambda_max = 0.02;
    // The commands as the laws give them: no adaptation, and a model neck gain of 1 so the
    // stabilizer does not rescale the neck command. With the rescaling (model = plant = 0.978, or
    // both 1) eq 15 here, near sigma_min 0.03, splits the first leg into 17.3 deg/s of neck yaw
    // and -2.7 of eye version against eq 16's 19.9 and 0.1, while kff_full's optFl reduction in
    // gazestab-slip stays 87 %: an open question of the full law, tracked in the closing note.
    s.controller.estimation.adaptation.enabled = false;
    s.controller.estimation.model.neck_gain = 1.0;
    auto sp = app::to_sim_params(s, 0);
    sp.ideal = true;
    sim::LockstepSim sim(s.robot, s.controller, sp, 1, self_motion());
    sim.run_until(kMotionStart + 0.3);
    return sim.step().cmd_deg_s;
  };
  const auto decoupled = run(Law::decoupled);
  const auto full = run(Law::full);
  ASSERT_GT(std::abs(decoupled[2]), 5.0f);  // neck yaw is working
  for (std::size_t i = 0; i < decoupled.size(); ++i) {
    EXPECT_NEAR(decoupled[i], full[i], 0.05F * std::abs(decoupled[2])) << "joint " << i;
  }
}

TEST(Lockstep, FusedBeatsKffUnderAnUnknownPush) {
  auto script = self_motion();
  script.push_amplitude_deg = 6.0;
  script.push_seed = 11;
  const auto kff = measure_slip(with(Source::kff, Law::decoupled), script, kMotionStart, kMotionEnd);
  const auto fused = measure_slip(with(Source::fused, Law::decoupled), script, kMotionStart, kMotionEnd);
  EXPECT_LT(fused.mean_deg_s, 0.8 * kff.mean_deg_s)
      << "kFF " << kff.mean_deg_s << " deg/s, fused " << fused.mean_deg_s;
}

TEST(Lockstep, VelocitySaturationHolds) {
  auto s = with(Source::kff, Law::decoupled);
  s.controller.stabilization.limits.neck_max_velocity.setConstant(8.0 * M_PI / 180.0);
  s.controller.stabilization.limits.eye_max_velocity.setConstant(6.0 * M_PI / 180.0);
  const auto stats = measure_slip(s, self_motion(), kMotionStart, kMotionEnd);
  EXPECT_GT(stats.max_abs_cmd_neck, 7.0);  // the limit is reached ...
  EXPECT_LE(stats.max_abs_cmd_neck, 8.0 + 0.35);  // ... and held (one neck velocity LSB)
  EXPECT_LE(stats.max_abs_cmd_eyes, 6.0 + 0.01);
}

TEST(Lockstep, DeterministicForASeed) {
  const auto s = with(Source::fused, Law::decoupled);
  const auto a = measure_slip(s, self_motion(), kMotionStart, 6.0, 5);
  const auto b = measure_slip(s, self_motion(), kMotionStart, 6.0, 5);
  const auto c = measure_slip(s, self_motion(), kMotionStart, 6.0, 6);
  EXPECT_EQ(a.mean_deg_s, b.mean_deg_s);
  EXPECT_NE(a.mean_deg_s, c.mean_deg_s);
}

/// Runs to mid-motion, breaks something at t_fault, and returns the report of every later cycle.
struct FaultRun {
  std::vector<loop::CycleReport> after;
  std::vector<double> sent_speeds;  ///< VELOCITY_MOVE speeds (raw) sent after the fault
};

FaultRun run_with_fault(app::Settings s, const std::function<void(FaultyTransport&, std::int64_t)>& arm) {
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 2, self_motion());
  FaultyTransport faulty(sim.transport());
  sim.run_until(kMotionStart + 0.5);
  EXPECT_EQ(sim.controller().report().safe, loop::SafeReason::none);
  const std::int64_t t_fault = sim.time_ns();
  arm(faulty, t_fault);
  FaultRun run;
  faulty.on_send = [&](const hal::CanFrame& f) {
    if ((f.data[0] & 0x7F) == 28) run.sent_speeds.push_back(std::int16_t(f.data[1] | f.data[2] << 8));
  };
  for (int i = 0; i < 20; ++i) run.after.push_back(sim.step(faulty));
  return run;
}

TEST(Safety, StaleEncodersZeroEveryReferenceWithinOnePeriod) {
  const auto s = with(Source::kff, Law::decoupled);
  const auto run = run_with_fault(s, [](FaultyTransport& f, std::int64_t t) { f.drop_positions_from_ns = t; });
  // The last position arrived at most one broadcast period (5 ms) before the fault; the
  // first cycle later than that plus the timeout must already be safe.
  const double period_s = 1.0 / s.controller.rate_hz;
  const auto limit = static_cast<std::size_t>(std::ceil((0.005 + static_cast<double>(s.controller.encoder_timeout_ns) * 1e-9) / period_s));
  ASSERT_GT(run.after.size(), limit + 1);
  for (std::size_t i = limit; i < run.after.size(); ++i) {
    EXPECT_EQ(run.after[i].safe, loop::SafeReason::stale_encoders) << "cycle " << i;
    for (const float v : run.after[i].cmd_deg_s) EXPECT_EQ(v, 0.0f);
  }
  EXPECT_NE(run.after.front().safe, loop::SafeReason::stale_encoders);  // not before its time
  // The zeros go out: the watchdog keeps being fed, with speed 0.
  ASSERT_GE(run.sent_speeds.size(), 6u);
  for (std::size_t i = run.sent_speeds.size() - 6; i < run.sent_speeds.size(); ++i) EXPECT_EQ(run.sent_speeds[i], 0);
}

TEST(Safety, LostStatusFramesAreRecoveredByAskingTheBoards) {
  // Every STATUS broadcast is lost: the controller asks GET_CONTROL_MODE and starts anyway.
  const auto s = with(Source::kff, Law::decoupled);
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 2, self_motion());
  FaultyTransport faulty(sim.transport());
  faulty.drop_status_from_ns = 0;
  int mode_queries = 0;
  faulty.on_send = [&](const hal::CanFrame& f) { mode_queries += (f.data[0] & 0x7F) == 7; };
  while (sim.time_s() < kMotionStart + 0.5) sim.step(faulty);
  EXPECT_EQ(sim.controller().report().safe, loop::SafeReason::none);
  EXPECT_GT(mode_queries, 0);
  EXPECT_LE(mode_queries, 6 * 2);  // 6 joints, at most every 0.5 s, answered at once
}

TEST(Safety, KffStartsWithoutAnImu) {
  const auto s = with(Source::kff, Law::decoupled);
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 2, self_motion());
  FaultyTransport faulty(sim.transport());
  faulty.drop_imu_from_ns = 0;
  while (sim.time_s() < kMotionStart + 0.5) sim.step(faulty);
  EXPECT_EQ(sim.controller().report().safe, loop::SafeReason::none);
  EXPECT_EQ(sim.controller().report().source, Source::kff);
}

TEST(Safety, FusedWaitsForTheImuConfiguration) {
  const auto s = with(Source::fused, Law::decoupled);
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 2, self_motion());
  FaultyTransport faulty(sim.transport());
  faulty.drop_imu_from_ns = 0;
  while (sim.time_s() < kMotionStart + 0.5) sim.step(faulty);
  EXPECT_NE(sim.controller().report().safe, loop::SafeReason::none);
  for (const float v : sim.controller().report().cmd_deg_s) EXPECT_EQ(v, 0.0f);
}

TEST(Safety, BusOffZeroesAtTheNextCycle) {
  const auto run = run_with_fault(with(Source::kff, Law::decoupled),
                                  [](FaultyTransport& f, std::int64_t t) { f.bus_off_from_ns = t; });
  EXPECT_EQ(run.after.front().safe, loop::SafeReason::bus_off);
  for (const float v : run.after.front().cmd_deg_s) EXPECT_EQ(v, 0.0f);
}

TEST(Safety, StaleImuFallsBackToKffAndKeepsStabilizing) {
  const auto s = with(Source::fused, Law::decoupled);
  const auto run = run_with_fault(s, [](FaultyTransport& f, std::int64_t t) { f.drop_imu_from_ns = t; });
  const auto& last = run.after.back();
  EXPECT_EQ(last.safe, loop::SafeReason::none);
  EXPECT_EQ(last.source, Source::kff);
  EXPECT_EQ(run.after.front().source, Source::fused);  // fresh samples were still within the timeout
  float moving = 0.0F;
  for (const float v : last.cmd_deg_s) moving += std::abs(v);
  EXPECT_GT(moving, 1.0F);  // the torso is moving and kFF compensates
}

TEST(Safety, StaleImuWithZeroFallbackStopsIfb) {
  auto s = with(Source::ifb, Law::decoupled);
  s.controller.estimation.imu_fallback = est::ImuFallback::zero;
  const auto run = run_with_fault(s, [](FaultyTransport& f, std::int64_t t) { f.drop_imu_from_ns = t; });
  EXPECT_EQ(run.after.back().source, Source::none);
  for (const float v : run.after.back().x_fp_dot) EXPECT_EQ(v, 0.0f);  // only the position hold acts
}

}  // namespace
}  // namespace gazestab::test
