// Sensor faults in lockstep with the simulated head: random POSITION frames for the eyes' board
// (issue 12 finding 3: cangen -I 131 -D r) are never believed, bring every reference to zero
// and the stabilizer back when they stop; NaN, infinite and absurd gyro samples are never fed to
// the estimator: the IMU goes stale, fused falls back to kFF, and comes back when they stop.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"

#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

using loop::SafeReason;

struct Rig {
  app::Settings s = kff_settings();
  sim::TorsoScript script = early_torso_motion();
  sim::LockstepSim sim{s.robot, s.controller, app::to_sim_params(s, 0), 2, script};
  FaultyTransport faulty{sim.transport()};

  const loop::CycleReport& step() { return sim.step(faulty); }
  bool within_limits(const loop::CycleReport& r) const {
    for (int j = 0; j < kNumJoints; ++j) {
      const auto& spec = s.robot.joints[static_cast<std::size_t>(j)];
      const auto q = static_cast<double>(r.q_deg[static_cast<std::size_t>(j)]);
      const double margin = s.controller.encoders.limit_margin_deg;
      if (!(q >= spec.min_deg - margin && q <= spec.max_deg + margin)) return false;
    }
    return true;
  }
};

bool all_zero(const loop::CycleReport& r) {
  for (const float c : r.cmd_deg_s) {
    if (c != 0.0F) return false;
  }
  return true;
}

TEST(SensorFaults, RandomEyePositionsAreRejectedSafeAndRecover) {
  Rig rig;
  while (rig.step().safe != SafeReason::none) ASSERT_LT(rig.sim.time_s(), 2.0);
  rig.sim.run_until(1.0);
  // 500 random POSITION frames from board 3 (eyes version, vergence), one every 2 ms.
  std::mt19937 random(12);
  int left = 500;
  int per_cycle = 0;
  rig.faulty.inject_receive = [&](hal::CanFrame& f) {
    if (per_cycle == 0 || left == 0) return false;
    --per_cycle;
    --left;
    f = hal::CanFrame{};
    f.id = 0x131;
    f.dlc = 8;
    for (auto& b : f.data) b = static_cast<std::uint8_t>(random());
    return true;
  };
  const double burst_start = rig.sim.time_s();
  bool went_safe = false;
  double safe_at = 0.0;
  while (left > 0) {
    per_cycle = 5;  // 10 ms cycles
    const auto& r = rig.step();
    ASSERT_TRUE(rig.within_limits(r)) << "a garbage position was believed at " << rig.sim.time_s();
    if (r.safe == SafeReason::implausible_encoders && !went_safe) {
      went_safe = true;
      safe_at = rig.sim.time_s();
    }
    if (went_safe) {
      EXPECT_EQ(r.safe, SafeReason::implausible_encoders) << rig.sim.time_s();
      EXPECT_TRUE(all_zero(r));
    }
  }
  ASSERT_TRUE(went_safe);
  EXPECT_LE(safe_at - burst_start, 0.03);  // reject_count 5 at 5 garbage frames a cycle
  const auto mask = rig.sim.controller().report().sensors.implausible_encoders;
  EXPECT_EQ(mask, (1U << index(Joint::eyes_version)) | (1U << index(Joint::eyes_vergence)));
  const auto& io = rig.sim.controller().counters().io;
  EXPECT_GT(io.encoder_out_of_limits, 900U);  // two axes per frame, nearly all far outside
  EXPECT_EQ(io.encoder_reanchors, 0U);
  // The board's own broadcasts drain the count; stabilizing again once the settle time passed
  // without a rejection (not before: garbage interleaved with good frames must not toggle it).
  const double burst_end = rig.sim.time_s();
  const double settle_s = static_cast<double>(rig.s.controller.encoders.settle_ns) * 1e-9;
  while (rig.step().safe != SafeReason::none) ASSERT_LT(rig.sim.time_s() - burst_end, settle_s + 0.1);
  EXPECT_GE(rig.sim.time_s() - burst_end, settle_s - 0.02);
  EXPECT_EQ(rig.sim.controller().report().sensors.implausible_encoders, 0U);
}

TEST(SensorFaults, ImplausibleGyroSamplesMakeFusedFallBackAndReturn) {
  auto s = sim_settings();
  s.controller.estimation.source = est::Source::fused;
  sim::TorsoScript still_then_moving;  // the gyro bias is calibrated at rest first
  still_then_moving.self_motion = true;
  still_then_moving.start_delay_s = 6.0;
  sim::LockstepSim sim{s.robot, s.controller, app::to_sim_params(s, 0), 2, still_then_moving};
  FaultyTransport faulty{sim.transport()};
  while (sim.step(faulty).safe != SafeReason::none) ASSERT_LT(sim.time_s(), 10.0);  // calibrated
  sim.run_until(6.5);
  ASSERT_EQ(sim.controller().report().source, est::Source::fused);
  const auto layout = xsens::mtdata_layout(s.controller.imu.output_mode, s.controller.imu.output_settings);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::array<std::array<float, 3>, 3> bad{{{nan, 0.0F, 0.0F}, {0.0F, inf, 0.0F}, {1e9F, 0.0F, 0.0F}}};
  std::uint16_t counter = 0;
  faulty.replace_imu = [&](std::span<std::uint8_t> out) {
    xsens::MtSample sample;
    sample.gyr = bad[counter % bad.size()];
    sample.counter = counter++;
    std::array<std::uint8_t, 128> payload{};
    const auto n = xsens::encode_mtdata(sample, layout, payload);
    return xsens::build_frame(xsens::Mid::MTData, std::span(payload).first(n), out);
  };
  for (int k = 0; k < 50; ++k) {
    const auto& r = sim.step(faulty);
    EXPECT_TRUE(r.sensors.gyro_implausible);
    EXPECT_EQ(r.imu_samples, 0U);
    for (const float c : r.cmd_deg_s) ASSERT_TRUE(std::isfinite(c));
  }
  EXPECT_EQ(sim.controller().report().safe, SafeReason::none);
  EXPECT_EQ(sim.controller().report().source, est::Source::kff);  // the IMU is stale
  EXPECT_GE(sim.controller().counters().io.gyro_rejected, 50U);  // every one, up to 16 reads a cycle
  faulty.replace_imu = nullptr;
  const double back = sim.time_s();
  while (sim.step(faulty).source != est::Source::fused) ASSERT_LT(sim.time_s() - back, 0.5);
  EXPECT_FALSE(sim.controller().report().sensors.gyro_implausible);
}

}  // namespace
}  // namespace gazestab::test
