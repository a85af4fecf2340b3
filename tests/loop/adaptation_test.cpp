// The neck model's online adaptation in the loop (lockstep, simulated time): from a model 30 %
// off in K and Tw and 10 ms off in Td, Exp A's looped torso motion brings the model to the
// plant within 20 s and the gaze to the matched model's; an external push (Exp B, unseen on the
// bus) leaves a matched model where it is.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

constexpr double kStartS = 4.0;    // calibration at rest, then the torso moves
constexpr double kAdaptS = 20.0;   // the target: within 20 s of motion
constexpr double kJudgeS = 3.0;    // slip compared over this much after it

struct Offset {
  double gain_factor, period_factor, dead_time_offset_s;
};

app::Settings ifb_neck_eyes(const Offset& off, bool adapt) {
  app::Settings s = sim_settings();
  s.controller.estimation.source = est::Source::ifb;
  s.controller.stabilization.law = stab::Law::decoupled;
  auto& m = s.controller.estimation.model;
  m.neck_gain *= off.gain_factor;
  m.neck_natural_period_s *= off.period_factor;
  m.neck_dead_time_s += off.dead_time_offset_s;
  s.controller.estimation.adaptation.enabled = adapt;
  s.controller.estimation.guard.enabled = false;  // the model alone: the guard would mask the off model
  return s;
}

sim::TorsoScript looped_exp_a() {
  sim::TorsoScript script;
  script.self_motion = true;
  script.loop = true;
  script.start_delay_s = kStartS;
  return script;
}

class FromAnOffModel : public ::testing::TestWithParam<Offset> {};

TEST_P(FromAnOffModel, ReachesThePlantAndTheMatchedModelsSlipWithin20sOfExpA) {
  const app::Settings s = ifb_neck_eyes(GetParam(), true);
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 1, looped_exp_a());
  sim.run_until(kStartS + kAdaptS);
  const SecondOrderResponse r = sim.controller().estimator().adaptation().response();
  EXPECT_NEAR(r.gain / kNeckResponse.gain, 1.0, 0.05);
  EXPECT_NEAR(r.natural_period_s / kNeckResponse.natural_period_s, 1.0, 0.10);
  EXPECT_NEAR(r.dead_time_s, kNeckResponse.dead_time_s, 0.003);
  // The internal model runs the adapted plant (re-parametrized at most 0.1 s ago).
  EXPECT_NEAR(sim.controller().estimator().model().params().neck_natural_period_s,
              r.natural_period_s, 0.01 * r.natural_period_s);

  const double t0 = kStartS + kAdaptS;
  const double adapted = measure_slip(s, looped_exp_a(), t0, t0 + kJudgeS, 1).mean_deg_s;
  const double matched =
      measure_slip(ifb_neck_eyes({1.0, 1.0, 0.0}, false), looped_exp_a(), t0, t0 + kJudgeS, 1).mean_deg_s;
  const double off = measure_slip(ifb_neck_eyes(GetParam(), false), looped_exp_a(), t0, t0 + kJudgeS, 1)
                         .mean_deg_s;
  EXPECT_LT(adapted, 1.1 * matched) << "adapted " << adapted << ", matched " << matched << ", not adapted " << off << " deg/s";
  EXPECT_GT(off, 1.5 * matched) << "the off model really hurts (else this test shows nothing)";
}

INSTANTIATE_TEST_SUITE_P(Adaptation, FromAnOffModel,
                         ::testing::Values(Offset{1.3, 1.3, 0.010}, Offset{0.7, 0.7, -0.010}),
                         [](const ::testing::TestParamInfo<Offset>& p) {
                           return p.param.gain_factor > 1.0 ? "KTwPlus30TdPlus10" : "KTwMinus30TdMinus10";
                         });

TEST(Adaptation, APushDoesNotMoveAMatchedModel) {
  const app::Settings s = ifb_neck_eyes({1.0, 1.0, 0.0}, true);
  sim::TorsoScript push;
  push.push_amplitude_deg = 10.0;  // Exp B
  push.push_seed = 1;
  push.start_delay_s = kStartS;
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 1, push);
  // The first seconds move the estimate by the start covariance's noise (with or without a
  // push: up to 8 % in K, 15 % in Tw, 4 ms in Td in 0.3 s); after them the push moves nothing.
  sim.run_until(kStartS + 5.0);
  const auto& adaptation = sim.controller().estimator().adaptation();
  double max_gain = 0.0, max_period = 0.0, max_dead_time = 0.0;
  while (sim.time_s() < kStartS + kAdaptS) {
    sim.step();
    const SecondOrderResponse r = adaptation.response();
    max_gain = std::max(max_gain, std::abs(r.gain / kNeckResponse.gain - 1.0));
    max_period = std::max(max_period, std::abs(r.natural_period_s / kNeckResponse.natural_period_s - 1.0));
    max_dead_time = std::max(max_dead_time, std::abs(r.dead_time_s - kNeckResponse.dead_time_s));
  }
  EXPECT_GT(adaptation.updates(), 1000u);  // the neck moved under our commands, against the push
  EXPECT_LT(max_gain, 0.03);
  EXPECT_LT(max_period, 0.10);
  EXPECT_LT(max_dead_time, 0.002);
}

}  // namespace
}  // namespace gazestab::test
