// Short versions of experiments A, B and C (a few seconds of motion, fewer conditions, one ray
// per pixel) through the same lockstep loop and camera as gazestab-sim: the ordering the paper
// reports must hold. The full runs and their numbers are in docs/results.md.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "experiments.hpp"
#include "report.hpp"

namespace gazestab::experiments {
namespace {

using est::Source;
using stab::Law;

RunOptions short_options(std::uint64_t seed = 1) {
  RunOptions o;
  o.settings = app::load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml");
  o.seed = seed;
  o.supersample = 1;
  o.threads = 2;
  return o;
}

/// `spec` with only these conditions (the baseline first when asked for).
ExperimentSpec only(ExperimentSpec spec, std::initializer_list<Condition> conditions) {
  spec.conditions.assign(conditions.begin(), conditions.end());
  return spec;
}

std::string describe(const ExperimentResult& r) {
  std::string s;
  for (const auto& c : r.conditions) {
    s += fmt::format("  {:<16} optFl {:.3f} px  authors {:.3f} px  reduction {:.1f} %  floor {:.3f} px  "
                     "wall {:.3f} px  wall floor {:.3f} px\n",
                     condition_name(c.condition), c.optfl_mean, c.optfl_authors_mean, c.reduction_pct,
                     c.optfl_floor_mean, c.wall_flow_px, c.wall_floor_px);
  }
  return s;
}

double mean_of(const ExperimentResult& r, Source s, Law l) {
  const ConditionResult* c = find(r, s, l);
  EXPECT_NE(c, nullptr);
  return c != nullptr ? c->optfl_mean : std::numeric_limits<double>::quiet_NaN();
}

TEST(Experiments, SpecsMatchTheIssue) {
  const auto a = make_experiment(Experiment::A, 1);
  const auto b = make_experiment(Experiment::B, 1);
  const auto c = make_experiment(Experiment::C, 1);
  // The paper's conditions, then each but the full law's again at the scene's depth.
  EXPECT_EQ(a.conditions.size(), 9u + 6u);
  EXPECT_EQ(b.conditions.size(), 3u + 2u);
  EXPECT_EQ(c.conditions.size(), 7u + 6u);
  for (const auto* s : {&a, &b, &c}) {
    EXPECT_TRUE(s->conditions.front().baseline());
    for (const Condition& k : s->conditions) {
      EXPECT_EQ(condition_name(k).ends_with("_wall"), k.at_scene_depth) << condition_name(k);
      EXPECT_FALSE(k.at_scene_depth && k.law == Law::full);
    }
    EXPECT_FALSE(s->script.loop);
    EXPECT_GE(s->window_start_s, s->script.start_delay_s);  // after the gyro calibration
  }
  EXPECT_TRUE(a.script.self_motion);
  EXPECT_EQ(a.script.push_amplitude_deg, 0.0);
  EXPECT_FALSE(b.script.self_motion);
  EXPECT_EQ(b.script.push_amplitude_deg, 10.0);
  EXPECT_TRUE(c.script.self_motion);
  EXPECT_GT(c.script.push_amplitude_deg, 0.0);
  // A covers the whole waypoint list: 16 legs of 20 deg at 20 deg/s with 0.5 s pauses.
  EXPECT_GT(a.window_end_s - a.window_start_s, 16 * 1.5);
  EXPECT_LT(a.window_end_s - a.window_start_s, 40.0);
}

// Exp A, the torso-roll legs (where the paper finds the eyes alone fail): kFF with the neck
// beats kFF with the eyes alone, and every compensation beats the baseline.
TEST(Experiments, ShortAOrdering) {
  auto spec = make_experiment(Experiment::A, 1);
  spec.window_start_s = spec.script.start_delay_s + 14.1;  // leg 9: torso roll to +20 deg
  spec.window_end_s = spec.window_start_s + 2.5;
  spec.sample_time_s = spec.window_start_s + 0.5;
  spec = only(spec, {{Source::none, Law::decoupled}, {Source::kff, Law::eyes_only},
                     {Source::kff, Law::decoupled}, {Source::ifb, Law::decoupled}});
  const auto r = run_experiment(spec, short_options());
  SCOPED_TRACE(describe(r));
  const double base = r.conditions.front().optfl_mean;
  ASSERT_GT(base, 0.5);  // the torso really moved the image
  EXPECT_LT(mean_of(r, Source::kff, Law::decoupled), 0.5 * base);
  EXPECT_LT(mean_of(r, Source::ifb, Law::decoupled), base);
  EXPECT_LT(mean_of(r, Source::kff, Law::decoupled), mean_of(r, Source::kff, Law::eyes_only));
  for (const auto& c : r.conditions) {
    EXPECT_EQ(c.t_s.size(), 125u);
    EXPECT_FALSE(c.sample_prev.empty());
  }
}

// Exp A's torso-roll legs with the camera-free measure: the eyes fixate at 0.78 m while the wall
// is at 0.94 m, so stabilizing the image at the wall's depth moves it less than the paper's
// fixation point, with the eyes alone and with the neck.
TEST(Experiments, AtTheWallsDepthTheImageMovesLessThanAtTheFixationPoint) {
  auto spec = make_experiment(Experiment::A, 1);
  spec.window_start_s = spec.script.start_delay_s + 14.1;
  spec.window_end_s = spec.window_start_s + 5.0;
  const RunOptions options = short_options();
  const double depth = scene_depth_m(options.settings.robot, plant_params(options));
  EXPECT_GT(depth, 0.9);
  EXPECT_LT(depth, 1.0);
  spec = only(spec, {{Source::none, Law::decoupled},
                     {Source::kff, Law::eyes_only, false}, {Source::kff, Law::eyes_only, true},
                     {Source::kff, Law::decoupled, false}, {Source::kff, Law::decoupled, true}});
  const auto slip = run_slip(spec, options);
  for (std::size_t i = 1; i < slip.size(); i += 2) {
    std::printf("%s %.3f, at the wall %.3f px/frame\n", condition_name(slip[i].condition).c_str(), slip[i].wall_flow_px,
                slip[i + 1].wall_flow_px);
  }
  // The eyes alone cannot cancel the camera's roll, which dominates here: a smaller gain.
  EXPECT_LT(slip[2].wall_flow_px, slip[1].wall_flow_px);
  EXPECT_LT(slip[4].wall_flow_px, 0.8 * slip[3].wall_flow_px);
}

// Exp B: an unseen push; iFB with the neck removes most of the image motion (the issue's target
// is 70 % over the whole run) and beats iFB with the eyes alone.
TEST(Experiments, ShortBOrdering) {
  auto spec = make_experiment(Experiment::B, 1);
  spec.window_start_s = spec.script.start_delay_s + 1.0;  // after the 1 s fade-in
  spec.window_end_s = spec.window_start_s + 3.0;
  spec = only(spec, {{Source::none, Law::decoupled}, {Source::ifb, Law::eyes_only},
                     {Source::ifb, Law::decoupled}});
  const auto r = run_experiment(spec, short_options());
  SCOPED_TRACE(describe(r));
  const double base = r.conditions.front().optfl_mean;
  ASSERT_GT(base, 0.5);
  EXPECT_LT(mean_of(r, Source::ifb, Law::decoupled), 0.3 * base);
  EXPECT_LT(mean_of(r, Source::ifb, Law::decoupled), mean_of(r, Source::ifb, Law::eyes_only));

  // gazestab-slip's camera-free measure tracks eq 17 here (the seed sweeps rely on it).
  const auto slip = run_slip(spec, short_options());
  ASSERT_EQ(slip.size(), r.conditions.size());
  for (std::size_t i = 1; i < slip.size(); ++i) {
    EXPECT_NEAR(slip[i].reduction_pct, r.conditions[i].reduction_pct, 3.0)
        << condition_name(slip[i].condition);
  }

  // The rotation-only floor: below every residual; each compensation reaches part of what was
  // achievable, the baseline none of it. The camera run measures the same frames the same way.
  for (std::size_t i = 0; i < slip.size(); ++i) {
    const SlipResult& w = slip[i];
    SCOPED_TRACE(condition_name(w.condition));
    EXPECT_EQ(r.conditions[i].wall_flow_px, w.wall_flow_px);
    EXPECT_EQ(r.conditions[i].wall_floor_px, w.floor_px);
    EXPECT_EQ(r.conditions[i].wall_achievable_pct, w.achievable_share_pct);
    EXPECT_GT(w.floor_px, 0.0);
    EXPECT_LT(w.floor_px, w.wall_flow_px);
    EXPECT_NEAR(w.floor_multiple, w.wall_flow_px / w.floor_px, 1e-12);
    if (w.condition.baseline()) {
      EXPECT_EQ(w.achievable_share_pct, 0.0);
      continue;
    }
    EXPECT_GT(w.achievable_share_pct, w.reduction_pct);  // the floor is above zero
    EXPECT_LE(w.achievable_share_pct, 100.0);
  }
}

// Eq 17's floor, on frames rendered from the floor's orientation: below the residual, and the
// share of the achievable reduction in (0, 100] (a second of Exp B).
TEST(Experiments, EqSeventeenFloorIsBelowTheResidual) {
  auto spec = make_experiment(Experiment::B, 2);
  spec.window_start_s = spec.script.start_delay_s + 1.0;
  spec.window_end_s = spec.window_start_s + 1.0;
  spec = only(spec, {{Source::none, Law::decoupled}, {Source::ifb, Law::decoupled}});
  RunOptions o = short_options(2);
  o.floor_frames = true;
  const auto r = run_experiment(spec, o);
  SCOPED_TRACE(describe(r));
  for (const auto& c : r.conditions) {
    EXPECT_EQ(c.optfl_floor.size(), c.optfl.size());
    EXPECT_GT(c.optfl_floor_mean, 0.0);
    EXPECT_LT(c.optfl_floor_mean, c.optfl_mean);
  }
  const ConditionResult& c = r.conditions.back();
  EXPECT_NEAR(c.floor_multiple, c.optfl_mean / c.optfl_floor_mean, 1e-12);
  EXPECT_GT(c.achievable_share_pct, c.reduction_pct);
  EXPECT_LE(c.achievable_share_pct, 100.0);
  EXPECT_EQ(r.conditions.front().achievable_share_pct, 0.0);
}

// Exp C: self-motion plus an unseen push; fused beats kFF, and iFB too or comes within 2 % of
// it, with the neck and with the eyes alone. (Fused's edge over iFB is small: both extrapolate
// the push the same way; fused also anticipates the torso's own accelerations. Over two legs of
// one seed it is within what any change to the shared estimator moves, e.g. 0.451 against 0.457
// px, then 0.451 against 0.447 when the sensing latency went per sample; the 20-seed sweeps,
// gazestab-slip and tools/sim/robustness.py, measure it.)
TEST(Experiments, ShortCFusedBeatsKffAndKeepsUpWithIfb) {
  auto spec = make_experiment(Experiment::C, 1);
  spec.window_end_s = spec.window_start_s + 6.0;
  std::erase_if(spec.conditions, [](const Condition& c) { return c.at_scene_depth; });
  const auto r = run_experiment(spec, short_options());
  SCOPED_TRACE(describe(r));
  for (const Law law : {Law::decoupled, Law::eyes_only}) {
    const double fused = mean_of(r, Source::fused, law);
    EXPECT_LT(fused, mean_of(r, Source::kff, law)) << control_name(law);
    EXPECT_LT(fused, 1.02 * mean_of(r, Source::ifb, law)) << control_name(law);
    EXPECT_LT(fused, 0.5 * r.conditions.front().optfl_mean) << control_name(law);
  }
}

// The same numbers on one thread as on two, and a report that names every condition.
TEST(Experiments, DeterministicWhateverTheThreadCountAndReports) {
  auto spec = make_experiment(Experiment::A, 3);
  spec.window_start_s = spec.script.start_delay_s + 0.3;
  spec.window_end_s = spec.window_start_s + 0.4;
  spec = only(spec, {{Source::none, Law::decoupled}, {Source::kff, Law::decoupled}});
  auto o = short_options(3);
  o.threads = 1;
  const auto one = run_experiment(spec, o);
  o.threads = 2;
  const auto two = run_experiment(spec, o);
  ASSERT_EQ(one.conditions.size(), two.conditions.size());
  for (std::size_t i = 0; i < one.conditions.size(); ++i) {
    EXPECT_EQ(one.conditions[i].optfl, two.conditions[i].optfl);
    EXPECT_EQ(one.conditions[i].optfl_authors, two.conditions[i].optfl_authors);
  }
  const std::string json = to_json(two, o);
  EXPECT_NE(json.find("\"experiment\": \"A\""), std::string::npos);
  EXPECT_NE(json.find("\"seed\": 3"), std::string::npos);
  EXPECT_NE(json.find("{\"source\": \"kff\", \"control\": \"neck_eyes\", \"optfl_mean\": "), std::string::npos);
  EXPECT_NE(json.find("\"reduction_pct\""), std::string::npos);
  EXPECT_NE(json.find("\"wall_floor_multiple\": "), std::string::npos);
  EXPECT_NE(json.find("\"optfl_floor_mean\": null"), std::string::npos);  // not rendered
  EXPECT_NE(json.find("\"plant\": {\"neck\": {\"gain\": 0.9780, \"natural_period_ms\": 16.000"), std::string::npos) << json;
  const cv::Mat img = plot(two);
  EXPECT_EQ(img.type(), CV_8UC3);
  EXPECT_GT(img.rows, 100);
}

// Safety of the slowdown toward the position limits (stabilization/limits.hpp): no neck or eye
// joint of the simulated plant touches its limit in Exp A or C, every source and law, on the
// plants of --plant-spread 0.3 whose necks reached their roll limit with a 60 ms reaction
// time (seeds 4, 9; gazestab-slip over seeds 1-20 in the commit's message). With 60 ms it does.
TEST(Experiments, NoHeadJointReachesItsLimitOnASpreadPlant) {
  for (const std::uint64_t seed : {4u, 9u}) {
    RunOptions o = short_options(seed);
    o.plant_spread = 0.3;
    for (const Experiment e : {Experiment::A, Experiment::C}) {
      for (const SlipResult& r : run_slip(make_experiment(e, seed), o)) {
        SCOPED_TRACE(fmt::format("seed {} {} {}", seed, to_string(e), condition_name(r.condition)));
        EXPECT_EQ(r.limit_steps, 0u);
        EXPECT_GT(r.min_room_deg, 0.1);
      }
    }
  }
  RunOptions o = short_options(4);
  o.plant_spread = 0.3;
  o.settings.controller.stabilization.limits.stop.latency_s = 0.06;
  std::uint64_t steps = 0;
  for (const SlipResult& r : run_slip(make_experiment(Experiment::A, 4), o)) steps += r.limit_steps;
  EXPECT_GT(steps, 0u);
}

TEST(SlipOptions, SeedsAreARangeOrACommaListAndNothingElse) {
  EXPECT_EQ(parse_seeds("7"), std::vector<std::uint64_t>({7}));
  EXPECT_EQ(parse_seeds("1-3"), std::vector<std::uint64_t>({1, 2, 3}));
  EXPECT_EQ(parse_seeds("1,3,5"), std::vector<std::uint64_t>({1, 3, 5}));
  EXPECT_EQ(parse_seeds("1-2,9"), std::vector<std::uint64_t>({1, 2, 9}));
  for (const char* bad : {"", "x", "1-", "-3", "3-1", "1,,2", "1,", " 1", "1 ", "1-2-3", "+4", "1.5", "1e3"}) {
    EXPECT_FALSE(parse_seeds(bad).has_value()) << "'" << bad << "'";
  }
}

TEST(SlipOptions, SettingsTheExperimentsWouldIgnoreAreNamed) {
  const app::Settings reference = short_options().settings;
  EXPECT_EQ(ignored_setting(reference, reference), "");
  app::Settings s = reference;
  s.sim.seed = 9;
  EXPECT_NE(ignored_setting(s, reference).find("[sim] seed"), std::string::npos);
  s = reference;
  s.controller.estimation.source = Source::kff;
  EXPECT_NE(ignored_setting(s, reference).find("[estimation] source"), std::string::npos);
  s = reference;
  s.transport = app::TransportKind::hardware;
  EXPECT_NE(ignored_setting(s, reference).find("transport"), std::string::npos);
  s = reference;
  s.controller.stabilization.depth_m = 2.0;
  EXPECT_NE(ignored_setting(s, reference).find("[stabilization] depth_m"), std::string::npos);
  s = reference;
  s.sim.plant.neck.Tw_s = 0.02;  // the plant is what the experiments are for: used, not ignored
  s.controller.estimation.model.neck_gain = 0.9;
  EXPECT_EQ(ignored_setting(s, reference), "");
}

TEST(SlipOptions, APlantSpreadDrawsOnePlantPerSeedForEveryCondition) {
  RunOptions o = short_options(4);
  EXPECT_EQ(describe_plant(plant_params(o)),
            "neck K 0.978 Tw 16.0 ms zeta 0.286 Td 27.0 ms; eyes K 1.000 Tw 8.0 ms zeta 0.700 Td 10.0 ms; "
            "torso tau 50.0 ms; imu +0.0 ms, phase random");
  o.plant_spread = 0.3;
  const sim::SimParams drawn = plant_params(o);
  EXPECT_EQ(drawn.neck.Tw_s, plant_params(o).neck.Tw_s);  // deterministic per seed
  EXPECT_NE(drawn.neck.Tw_s, kNeckResponse.natural_period_s);
  o.seed = 5;
  EXPECT_NE(plant_params(o).neck.Tw_s, drawn.neck.Tw_s);
}

}  // namespace
}  // namespace gazestab::experiments
