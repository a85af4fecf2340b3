// SensingLatency alone on synthetic signals: a head turning (three sines per axis, torso and neck
// joints through a fixed J_w), encoders quantized to 0.088 deg and broadcast every 5 ms, a 100 Hz
// loop (and a 200 Hz one holding the 100 Hz gyro every other cycle), the gyro lagging the joints
// by a known fractional delay with white noise. It recovers the lag, a still head leaves the
// estimate where it is, it stays within its bounds, and it allocates nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/allocation_counter.hpp"
#include "estimation/sensing_latency.hpp"

namespace gazestab::est {
namespace {

constexpr double kDt = 0.01;
constexpr double kDeg = 0.017453292519943295;
constexpr double kTickRad = kDeg / 11.375;
constexpr double kConfiguredS = 0.005;

/// Joint velocities: per joint three sines (0.6 .. 3 Hz), about 20 deg/s each; or still.
class TurningHead {
 public:
  explicit TurningHead(double gyro_lag_s) : lag_s_(gyro_lag_s) {
    J_w_ << 1.0, 0.0, 0.2, 0.9, 0.0, 0.1,  //
        0.0, 1.0, 0.0, 0.0, 0.95, 0.0,      //
        0.1, 0.0, 1.0, 0.2, 0.0, 1.0;
  }
  void set_still(bool still) { still_ = still; }

  /// Position of the joints at t (rad), the integral of q_dot.
  Eigen::Matrix<double, 6, 1> q(double t) const {
    Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
    if (still_) return frozen_q_;
    for (int j = 0; j < 6; ++j) {
      for (int i = 0; i < 3; ++i) {
        const double w = 2.0 * M_PI * kHz[i] * (1.0 + 0.07 * j);
        q(j) += kAmp / w * std::sin(w * t + 0.9 * j + 2.1 * i);
      }
    }
    return q;
  }
  Eigen::Vector3d head_rate(double t) const {
    if (still_) return Eigen::Vector3d::Zero();
    constexpr double h = 1e-5;
    return J_w_ * ((q(t + h) - q(t - h)) / (2.0 * h));
  }

  /// One loop cycle at t_k = 24 ms + k dt: encoders broadcast every 5 ms (4 ms old), gyro
  /// sample of the motion lag_s_ ago; `gyro_new` false: the last sample held (an IMU slower
  /// than the loop).
  bool step(SensingLatency& est, double t, std::mt19937_64& rng, double dt = kDt, bool gyro_new = true) {
    const double t_enc = t - 0.004;
    Eigen::Matrix<double, 6, 1> q_enc = q(t_enc);
    if (!still_) frozen_q_ = q_enc;
    q_enc = (q_enc / kTickRad).array().round().matrix() * kTickRad;
    std::normal_distribution<double> noise(0.0, 0.7 * kDeg);
    if (gyro_new) g_ = head_rate(t - lag_s_) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    return est.update(J_w_, q_enc, 0.004, g_, gyro_new, gyro_new ? 0.0 : dt, dt);
  }

 private:
  static constexpr double kHz[3] = {0.6, 1.3, 2.9};
  static constexpr double kAmp = 20.0 * kDeg;
  double lag_s_;
  bool still_ = false;
  Eigen::Matrix<double, 3, 6> J_w_;
  Eigen::Matrix<double, 6, 1> frozen_q_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Vector3d g_ = Eigen::Vector3d::Zero();
};

/// Runs `seconds` of cycles from `t0`. \return the time reached.
double run(SensingLatency& est, TurningHead& head, double t0, double seconds, std::mt19937_64& rng) {
  double t = t0;
  for (int k = 0; k < static_cast<int>(seconds / kDt); ++k, t += kDt) head.step(est, t, rng);
  return t;
}

class KnownLag : public ::testing::TestWithParam<double> {};

TEST_P(KnownLag, IsRecoveredWithin1_5ms) {
  const double gyro_lag_s = GetParam();
  SensingLatency est({}, kConfiguredS);
  TurningHead head(gyro_lag_s);
  std::mt19937_64 rng(3);
  run(est, head, 0.024, 20.0, rng);
  // L counts the boards' 1 ms before a joint moves on top of the gyro's lag behind the joints,
  // less the half cycle the gyro's bytes wait for the read on average (here they never wait).
  const double truth_s = gyro_lag_s + kBoardCycleS -
                         SensingLatency::kReadWaitCycles * kDt;
  EXPECT_NEAR(est.latency_s(), truth_s, 0.0015) << "measured " << est.measured_s();
  EXPECT_GT(est.correlation(), 0.8);
}

INSTANTIATE_TEST_SUITE_P(SensingLatency, KnownLag, ::testing::Values(0.0073, 0.0137, 0.0226, 0.0318),
                         [](const ::testing::TestParamInfo<double>& p) {
                           return "Lag" + std::to_string(static_cast<int>(std::lround(p.param * 1e6))) + "us";
                         });

TEST_P(KnownLag, IsRecoveredWithin1_5msAt200HzWithThe100HzImu) {
  const double gyro_lag_s = GetParam();
  constexpr double kDt200 = 0.005;
  SensingLatency est({}, kConfiguredS);
  TurningHead head(gyro_lag_s);
  std::mt19937_64 rng(3);
  double t = 0.024;
  for (int k = 0; k < 4000; ++k, t += kDt200) head.step(est, t, rng, kDt200, k % 2 == 0);
  const double truth_s = gyro_lag_s + kBoardCycleS - SensingLatency::kReadWaitCycles * kDt200;
  EXPECT_NEAR(est.latency_s(), truth_s, 0.0015) << "measured " << est.measured_s();
  EXPECT_GT(est.correlation(), 0.8);
}

TEST(SensingLatency, AStillHeadDoesNotMoveTheEstimate) {
  SensingLatency est({}, kConfiguredS);
  TurningHead head(0.025);
  std::mt19937_64 rng(5);
  head.set_still(true);
  double t = run(est, head, 0.024, 10.0, rng);
  EXPECT_EQ(est.latency_s(), kConfiguredS);  // nothing to correlate from the start
  EXPECT_EQ(est.samples(), 0u);
  head.set_still(false);
  t = run(est, head, t, 15.0, rng);
  const double moved = est.latency_s();
  EXPECT_GT(moved, kConfiguredS + 0.01);  // the motion moved it
  head.set_still(true);
  run(est, head, t, 20.0, rng);
  EXPECT_EQ(est.latency_s(), moved);
}

TEST(SensingLatency, StaysWithinItsBounds) {
  SensingLatencyParams params;
  params.max_s = 0.030;
  SensingLatency est(params, kConfiguredS);
  TurningHead head(0.045);
  std::mt19937_64 rng(7);
  run(est, head, 0.024, 20.0, rng);
  EXPECT_NEAR(est.latency_s(), params.max_s, 1e-12);
}

TEST(SensingLatency, AllocatesNothingInTheLoop) {
  SensingLatency est({}, kConfiguredS);
  TurningHead head(0.015);
  std::mt19937_64 rng(9);
  int offers = 0;
  double t = 0.024;
  const test::AllocationCounter counter;
  for (int k = 0; k < 1000; ++k, t += kDt) {
    if (head.step(est, t, rng)) ++offers;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(offers, 5);  // the estimate moved and was offered
}

}  // namespace
}  // namespace gazestab::est
