// The torso fit on synthetic records: a joint stepped independently of the fit's integration (the
// board's reference ramped in its own 1 ms cycles, the first order by Euler at 10 us), sniffed
// commands at a host's 10 ms, encoders every 5 ms quantised to the torso's 11.375 ticks/deg with
// white noise.
#include "identification/torso_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace gazestab::ident {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct SyntheticTorso {
  TorsoParams truth{1.0, 0.065, 0.0008};
  double accel = 1000.0 * kDeg;
  double tick_rad = kDeg / 11.375;
  double noise_rad = 0.02 * kDeg;
  double speed = 20.0 * kDeg;
  int legs = 4;  ///< moves of 1 s, each followed by a 0.5 s pause
};

/// Exp A's pattern: +v, -v, -v, +v legs of 1 s with 0.5 s pauses, after 1 s at rest.
double host_command(const SyntheticTorso& s, double t) {
  static constexpr std::array<double, 4> kSign{1, -1, -1, 1};
  const double u = t - 1.0;
  if (u < 0.0) return 0.0;
  const auto leg = static_cast<std::size_t>(u / 1.5);
  if (leg >= static_cast<std::size_t>(s.legs) || u - 1.5 * static_cast<double>(leg) >= 1.0) return 0.0;
  return kSign[leg % 4] * s.speed;
}

TorsoRecord synthetic_record(const SyntheticTorso& s) {
  constexpr double h = 10e-6;
  TorsoRecord rec;
  rec.t_end_s = 1.0 + 1.5 * s.legs + 0.5;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, s.noise_rad);
  double set = 0.0, ref = 0.0, y = 0.0, q = 0.3;  // board: the latest command and its reference
  std::size_t pending = 0;                         // the next command the board has not taken yet
  const auto steps = static_cast<long>(std::lround(rec.t_end_s / h));
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * h;
    if (k % 1000 == 0) rec.command.push_back({t, host_command(s, t), s.accel});  // 10 ms host
    while (pending < rec.command.size() && rec.command[pending].t_s + s.truth.dead_time_s <= t) set = rec.command[pending++].velocity;
    if (k % 100 == 0) ref += std::clamp(set - ref, -s.accel * 1e-3, s.accel * 1e-3);  // the board's 1 ms ramp
    y += h * (s.truth.gain * ref - y) / s.truth.time_constant_s;
    q += h * y;
    if (k % 500 == 230) rec.position.push_back({t, s.tick_rad * std::round((q + noise(rng)) / s.tick_rad)});
  }
  return rec;
}

TEST(TorsoFit, SettledStartIsTheFirstHoldOfItsLength) {
  const std::vector<TorsoCommand> c{{0.0, 1.0, 0.0}, {0.2, 2.0, 0.0}, {0.3, 2.0, 0.0}, {0.9, 3.0, 0.0}};
  EXPECT_DOUBLE_EQ(settled_start(c, 0.5, 2.0), 0.7);
  EXPECT_DOUBLE_EQ(settled_start(c, 1.5, 2.0), 2.0);  // never: the end
}

TEST(TorsoFit, ModelReproducesTheIndependentJoint) {
  SyntheticTorso s;
  s.tick_rad = 1e-9;
  s.noise_rad = 1e-12;
  TorsoRecord rec = synthetic_record(s);
  // The board's reference steps once a millisecond: on average the continuous ramp half a
  // millisecond earlier.
  TorsoParams effective = s.truth;
  effective.dead_time_s -= 0.0005;
  const auto model = simulate_torso(rec, effective, 0.3);
  double worst = 0.0;
  for (std::size_t i = 0; i < model.size(); ++i) worst = std::max(worst, std::abs(model[i] - rec.position[i].value));
  EXPECT_LT(worst, 0.005 * kDeg);  // the motion is 20 deg; tau's lag 1.3 deg
}

void expect_recovers(const SyntheticTorso& s) {
  const TorsoJointIdentification id = identify_torso_joint(synthetic_record(s), {1.0, 0.05, 0.002});
  ASSERT_TRUE(id.excited);
  EXPECT_EQ(id.command_steps, 2 * s.legs);
  const TorsoFit& f = id.fit;
  EXPECT_TRUE(f.converged);
  for (const auto& w : distrust("torso_yaw", id, {})) ADD_FAILURE() << w;
  EXPECT_NEAR(f.params.time_constant_s, s.truth.time_constant_s, 0.03 * s.truth.time_constant_s);
  EXPECT_NEAR(f.params.dead_time_s, s.truth.dead_time_s - 0.0005, 0.0015);  // the board's steps: above
  EXPECT_NEAR(f.params.gain, s.truth.gain, 0.02);
  // The confidence covers the error and is not vacuous.
  EXPECT_LT(std::abs(f.params.time_constant_s - s.truth.time_constant_s), 2.0 * f.half_width_95.time_constant_s);
  EXPECT_LT(f.half_width_95.time_constant_s, 0.05 * s.truth.time_constant_s);
  EXPECT_GT(f.half_width_95.time_constant_s, 0.0);
}

TEST(TorsoFit, RecoversASlowTorsoThroughQuantisedNoisyEncoders) { expect_recovers(SyntheticTorso{}); }

TEST(TorsoFit, RecoversAFastTorsoWithALongerDelay) {
  SyntheticTorso s;
  s.truth = {0.95, 0.035, 0.004};
  expect_recovers(s);
}

TEST(TorsoFit, AJointThatOnlyRestsIsNotExcited) {
  SyntheticTorso s;
  s.legs = 1;  // one move: two steps
  const TorsoJointIdentification id = identify_torso_joint(synthetic_record(s), {});
  EXPECT_EQ(id.command_steps, 2);
  EXPECT_FALSE(id.excited);
}

TEST(TorsoFit, AJointThatDoesNotFollowItsCommandsIsDistrusted) {
  SyntheticTorso s;
  TorsoRecord rec = synthetic_record(s);
  for (auto& p : rec.position) p.value = 0.3;  // commands, but the encoders never move
  const TorsoJointIdentification id = identify_torso_joint(rec, {});
  ASSERT_TRUE(id.excited);
  const auto why = distrust("torso_pitch", id, {});
  ASSERT_FALSE(why.empty());
  EXPECT_NE(why.front().find("moved"), std::string::npos) << why.front();
}

}  // namespace
}  // namespace gazestab::ident
