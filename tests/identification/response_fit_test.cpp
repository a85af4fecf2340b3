#include "identification/response_fit.hpp"

#include <gtest/gtest.h>

#include "identification/joint_identification.hpp"
#include "identification/lag.hpp"
#include "identification/synthetic_plant.hpp"

namespace gazestab::ident {
namespace {

using test::SyntheticPlant;

ResponseParams nominal_neck() { return {0.978, 0.016, 0.286, 0.027}; }

ResponseData encoder_data(const JointRecord& r) {
  return {r.command, r.position, Measured::position, r.t_begin_s, r.t_end_s};
}

void expect_recovers(const ResponseFit& f, const ResponseParams& truth, double rel, double delay_s) {
  EXPECT_NEAR(f.params.gain, truth.gain, rel * truth.gain);
  EXPECT_NEAR(f.params.natural_period_s, truth.natural_period_s, rel * truth.natural_period_s);
  EXPECT_NEAR(f.params.damping, truth.damping, rel * truth.damping);
  EXPECT_NEAR(f.params.dead_time_s, truth.dead_time_s, delay_s);
}

TEST(ResponseFit, ModelReproducesTheIndependentPlantExactly) {
  SyntheticPlant sp;
  sp.tick_rad = 1e-9;  // no quantisation
  const auto r = test::synthetic_record(sp, test::neck_excitation());
  const auto model = simulate_response(encoder_data(r), sp.truth, 0.2);
  double worst = 0.0;
  for (std::size_t i = 0; i < model.size(); ++i) worst = std::max(worst, std::abs(model[i] - r.position[i].value));
  EXPECT_LT(worst, 2e-5);  // rad: the grids' discretisation only (the motion is ~0.06 rad)
}

TEST(ResponseFit, EncodersRecoverAPlantThirtyPercentFromTheStart) {
  const SyntheticPlant sp;  // K 0.9, Tw 19 ms, zeta 0.35, Td 33 ms; 11.375 ticks/deg
  const auto r = test::synthetic_record(sp, test::neck_excitation());
  const ResponseFit f = fit_response(encoder_data(r), nominal_neck());
  EXPECT_TRUE(f.converged);
  expect_recovers(f, sp.truth, 0.05, 0.001);
  EXPECT_LT(f.relative_residual(), 0.02);
  // The confidence covers the error and is not vacuous.
  EXPECT_LT(std::abs(f.params.natural_period_s - sp.truth.natural_period_s), 2.0 * f.half_width_95.natural_period_s);
  EXPECT_LT(f.half_width_95.natural_period_s, 0.05 * sp.truth.natural_period_s);
}

TEST(ResponseFit, GyroRecoversThePlantWithItsLatencyInTheDelay) {
  const SyntheticPlant sp;
  const auto r = test::synthetic_record(sp, test::neck_excitation());
  const ResponseFit f = fit_response({r.command, r.gyro_rate, Measured::velocity, r.t_begin_s, r.t_end_s}, nominal_neck());
  ResponseParams seen = sp.truth;
  seen.dead_time_s += sp.gyro_latency_s;
  expect_recovers(f, seen, 0.05, 0.001);
}

TEST(Lag, CrossCorrelationFindsTheGyroLatencyBehindFineEncoders) {
  SyntheticPlant sp;
  sp.tick_rad = 1e-6;
  sp.gyro_gain = 1.1;
  const auto r = test::synthetic_record(sp, test::neck_excitation());
  const LagEstimate e = estimate_lag(r.gyro_rate, differentiate(r.position), 0.0, 0.06);
  EXPECT_NEAR(e.lag_s, sp.gyro_latency_s, 0.0005);
  EXPECT_NEAR(e.scale, 1.1, 0.02);
  EXPECT_GT(e.correlation, 0.99);
  EXPECT_LT(e.half_width_95_s, 0.001);
}

TEST(Lag, CoarseEncodersDifferencedBiasTheLagAndTheirFitDoesNot) {
  const SyntheticPlant sp;  // 11.375 ticks/deg: 18 deg/s per tick and 5 ms
  const auto r = test::synthetic_record(sp, test::neck_excitation());
  const double raw = estimate_lag(r.gyro_rate, differentiate(r.position), 0.0, 0.06).lag_s;
  EXPECT_GT(std::abs(raw - sp.gyro_latency_s), 0.001);  // why identify_joint does not use them
  const auto id = identify_joint(r, nominal_neck());
  EXPECT_NEAR(id.latency->lag_s, sp.gyro_latency_s, 0.0005);
  EXPECT_LT(id.latency->half_width_95_s, 0.0015);
}

TEST(JointIdentification, CombinesBothFitsAndTrustsAGoodRecord) {
  const SyntheticPlant sp;
  const auto id = identify_joint(test::synthetic_record(sp, test::neck_excitation()), nominal_neck());
  EXPECT_NEAR(id.gain.value, sp.truth.gain, 0.03 * sp.truth.gain);
  EXPECT_NEAR(id.natural_period_s.value, sp.truth.natural_period_s, 0.05 * sp.truth.natural_period_s);
  EXPECT_NEAR(id.damping.value, sp.truth.damping, 0.05 * sp.truth.damping);
  EXPECT_NEAR(id.dead_time_s.value, sp.truth.dead_time_s, 0.001);
  EXPECT_TRUE(distrust("neck_pitch", id, {}).empty()) << distrust("neck_pitch", id, {}).front();
}

TEST(JointIdentification, DistrustsAJointThatDoesNotMove) {
  SyntheticPlant sp;
  sp.truth.gain = 0.02;  // a joint that does not follow its commands (brake, wrong axis)
  const auto id = identify_joint(test::synthetic_record(sp, test::neck_excitation()), nominal_neck());
  const auto why = distrust("neck_pitch", id, {});
  ASSERT_FALSE(why.empty());
  EXPECT_NE(why.front().find("moved"), std::string::npos) << why.front();
}

TEST(JointIdentification, DistrustsAGyroThatIsNotTheJoint) {
  SyntheticPlant sp;
  sp.gyro_noise_rad_s = 40.0 * M_PI / 180.0;  // noise as large as the motion
  const auto id = identify_joint(test::synthetic_record(sp, test::neck_excitation()), nominal_neck());
  EXPECT_FALSE(distrust("neck_pitch", id, {}).empty());
}

TEST(Combine, WeightsByConfidence) {
  const Estimate c = combine({{1.0, 0.1}, {2.0, 0.2}});
  EXPECT_NEAR(c.value, (1.0 / 0.01 + 2.0 / 0.04) / (1.0 / 0.01 + 1.0 / 0.04), 1e-12);
  EXPECT_LT(c.half_width_95, 0.1);
}

}  // namespace
}  // namespace gazestab::ident
