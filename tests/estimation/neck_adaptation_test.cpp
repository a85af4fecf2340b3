// NeckAdaptation alone on a simulated neck (sim::VelocityPlant at 1 ms, encoders quantized to
// 11.375 ticks/deg and broadcast every 5 ms, a 100 Hz loop): it converges from a model 30 % off
// in K and Tw and 10 ms off in Td, stays where it is without excitation, and allocates nothing.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <string>

#include "common/allocation_counter.hpp"
#include "estimation/neck_adaptation.hpp"
#include "sim/joint_plant.hpp"

namespace gazestab::est {
namespace {

constexpr double kDt = 0.01;
constexpr double kDeg = 0.017453292519943295;
constexpr double kTickRad = kDeg / 11.375;

/// Three neck joints and their encoders; the loop runs 24 ms after the plant's start (the
/// lockstep phase: each cycle sees the broadcast of 4 ms before), a command acts from the
/// boards' next 1 ms.
class SyntheticNeck {
 public:
  explicit SyntheticNeck(const sim::JointDynamics& dyn) {
    for (sim::VelocityPlant& p : plants_) p = sim::VelocityPlant(dyn);
    advance(Eigen::Vector3d::Zero(), 24);
  }
  /// The plant until the next cycle, under `u` (rad/s) from the boards' next 1 ms.
  void advance(const Eigen::Vector3d& u, int ms = 10) {
    for (int i = 0; i < ms; ++i) {
      ++now_ms_;
      const Eigen::Vector3d& acting = i == 0 ? acting_ : u;
      for (int a = 0; a < 3; ++a) {
        const double y0 = plants_[static_cast<std::size_t>(a)].velocity();
        const double y1 = plants_[static_cast<std::size_t>(a)].step(acting(a));
        q_(a) += 0.5 * (y0 + y1) * sim::kStepS;
      }
      if (now_ms_ % 5 == 0) {
        encoders_ = (q_ / kTickRad).array().round().matrix() * kTickRad;
        stamp_ms_ = now_ms_;
      }
    }
    acting_ = u;
  }
  const Eigen::Vector3d& encoders() const { return encoders_; }
  double age_s() const { return static_cast<double>(now_ms_ - stamp_ms_) * 1e-3; }

 private:
  std::array<sim::VelocityPlant, 3> plants_{};
  Eigen::Vector3d acting_ = Eigen::Vector3d::Zero();  ///< the boards' reference
  Eigen::Vector3d q_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d encoders_ = Eigen::Vector3d::Zero();
  long now_ms_ = 0;
  long stamp_ms_ = 0;
};

/// Exp A-like neck commands: per axis, 0 or up to +-25 deg/s held 0.1 .. 0.6 s.
class StepCommands {
 public:
  explicit StepCommands(unsigned seed) : rng_(seed) {}
  const Eigen::Vector3d& next() {
    for (int a = 0; a < 3; ++a) {
      if (--hold_[static_cast<std::size_t>(a)] > 0) continue;
      hold_[static_cast<std::size_t>(a)] = std::uniform_int_distribution<int>(10, 60)(rng_);
      const bool still = std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < 0.3;
      u_(a) = still ? 0.0 : std::uniform_real_distribution<double>(-25.0, 25.0)(rng_) * kDeg;
    }
    return u_;
  }

 private:
  std::mt19937 rng_;
  std::array<int, 3> hold_{};
  Eigen::Vector3d u_ = Eigen::Vector3d::Zero();
};

SecondOrderResponse off_model(double gain_factor, double period_factor, double dead_time_offset_s) {
  return {kNeckResponse.gain * gain_factor, kNeckResponse.natural_period_s * period_factor,
          kNeckResponse.damping, kNeckResponse.dead_time_s + dead_time_offset_s};
}

/// Runs `seconds` of commands from `commands` (zero commands when null) through the plant and
/// the adaptation, a loop cycle every `period_ms`.
void run(NeckAdaptation& adaptation, SyntheticNeck& neck, StepCommands* commands, double seconds,
         int period_ms = 10) {
  const double dt = 1e-3 * period_ms;
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
  for (int k = 0; k < static_cast<int>(std::lround(seconds / dt)); ++k) {
    adaptation.update(neck.encoders(), neck.age_s(), u_prev, dt);
    const Eigen::Vector3d u = commands != nullptr ? commands->next() : Eigen::Vector3d::Zero();
    neck.advance(u, period_ms);
    u_prev = u;
  }
}

struct Start {
  double gain_factor, period_factor, dead_time_offset_s;
};

class FromAnOffModel : public ::testing::TestWithParam<Start> {};

TEST_P(FromAnOffModel, ConvergesToThePlantWithin20s) {
  const Start s = GetParam();
  NeckAdaptation adaptation({true, 10.0, 0.5},
                            off_model(s.gain_factor, s.period_factor, s.dead_time_offset_s));
  SyntheticNeck neck(sim::kNeckDynamics);
  StepCommands commands(3);
  run(adaptation, neck, &commands, 20.0);
  const SecondOrderResponse r = adaptation.response();
  EXPECT_NEAR(r.gain / kNeckResponse.gain, 1.0, 0.03);
  EXPECT_NEAR(r.natural_period_s / kNeckResponse.natural_period_s, 1.0, 0.10);
  EXPECT_NEAR(r.damping / kNeckResponse.damping, 1.0, 0.20);
  EXPECT_NEAR(r.dead_time_s, kNeckResponse.dead_time_s, 0.002);
  EXPECT_GT(adaptation.updates(), 1000u);
}

INSTANTIATE_TEST_SUITE_P(NeckAdaptation, FromAnOffModel,
                         ::testing::Values(Start{1.3, 1.3, 0.010}, Start{0.7, 0.7, -0.010},
                                           Start{1.3, 0.7, 0.010}, Start{0.7, 1.3, -0.010}),
                         [](const ::testing::TestParamInfo<Start>& p) {
                           const Start& s = p.param;
                           return std::string(s.gain_factor > 1.0 ? "KPlus" : "KMinus") +
                                  (s.period_factor > 1.0 ? "TwPlus" : "TwMinus") +
                                  (s.dead_time_offset_s > 0.0 ? "TdPlus" : "TdMinus");
                         });

// At 4 and 3 ms the encoders' 5 ms samples fall at a different age each cycle and some cycles
// get none: the increments must be aligned with the samples' own times (K came out 10 % low).
class AtALoopPeriod : public ::testing::TestWithParam<int> {};

TEST_P(AtALoopPeriod, StaysOnAMatchedPlant) {
  NeckAdaptation adaptation({true, 10.0, 0.5}, kNeckResponse);
  SyntheticNeck neck(sim::kNeckDynamics);
  StepCommands commands(5);
  run(adaptation, neck, &commands, 20.0, GetParam());
  const SecondOrderResponse r = adaptation.response();
  EXPECT_NEAR(r.gain / kNeckResponse.gain, 1.0, 0.02);
  EXPECT_NEAR(r.natural_period_s / kNeckResponse.natural_period_s, 1.0, 0.10);
  EXPECT_NEAR(r.dead_time_s, kNeckResponse.dead_time_s, 0.002);
}

INSTANTIATE_TEST_SUITE_P(NeckAdaptation, AtALoopPeriod, ::testing::Values(10, 5, 4, 3),
                         [](const ::testing::TestParamInfo<int>& p) { return std::to_string(p.param) + "ms"; });

TEST(NeckAdaptation, AStillNeckMovesNothing) {
  NeckAdaptation adaptation({true, 10.0, 0.5}, off_model(1.3, 1.3, 0.010));
  SyntheticNeck neck(sim::kNeckDynamics);
  run(adaptation, neck, nullptr, 10.0);
  EXPECT_EQ(adaptation.updates(), 0u);
  EXPECT_EQ(adaptation.theta(), NeckAdaptation::Vector::Ones());
}

TEST(NeckAdaptation, StaysWithinItsBound) {
  // A plant far outside the bound: the estimate stops at it.
  sim::JointDynamics slow = sim::kNeckDynamics;
  slow.Tw_s *= 2.5;
  NeckAdaptation adaptation({true, 10.0, 0.2}, kNeckResponse);
  SyntheticNeck neck(slow);
  StepCommands commands(5);
  run(adaptation, neck, &commands, 20.0);
  // Bounded (the misfit drives some parameters to the bound).
  EXPECT_LE(adaptation.theta().maxCoeff(), 1.2);
  EXPECT_GE(adaptation.theta().minCoeff(), 0.8);
  EXPECT_GT((adaptation.theta().array() - 1.0).abs().maxCoeff(), 0.2 - 1e-12);
}

TEST(NeckAdaptation, AllocatesNothingInTheLoop) {
  NeckAdaptation adaptation({true, 10.0, 0.5}, off_model(1.3, 1.3, 0.010));
  SyntheticNeck neck(sim::kNeckDynamics);
  StepCommands commands(7);
  Eigen::Vector3d u_prev = Eigen::Vector3d::Zero();
  int new_models = 0;
  const test::AllocationCounter counter;
  for (int k = 0; k < 500; ++k) {
    if (adaptation.update(neck.encoders(), neck.age_s(), u_prev, kDt)) ++new_models;
    u_prev = commands.next();
    neck.advance(u_prev);
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(new_models, 10);  // the re-parametrization ran too
}

}  // namespace
}  // namespace gazestab::est
