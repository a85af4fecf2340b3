// SensingLatency alone on synthetic signals: a head turning (three sines per axis, torso and neck
// joints through a fixed J_w), encoders quantized to 0.088 deg and broadcast every 5 ms, a 100 Hz
// loop (a 200 Hz one holding the 100 Hz gyro every other cycle, a 250 Hz one reading it 8 and 12 ms
// apart by turns), the gyro lagging the joints by a known fractional delay with white noise. It
// recovers the lag, a still head leaves the estimate where it is, it stays within its bounds, and
// it allocates nothing; the samples' clock makes their times uniform.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/allocation_counter.hpp"
#include "estimation/sensing_latency.hpp"

namespace gazestab::est {
namespace {

constexpr double kDt = 0.01;
constexpr double kImuPeriod = 0.01;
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
  void set_J_w(int row, int col, double value) { J_w_(row, col) = value; }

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
    return cycle(est, t, dt, t - 0.004, gyro_new ? t : kNoSample, rng);
  }

  /// One loop cycle at t: the encoders' latest sample is from t_enc, the gyro's (read now) made
  /// at t_gyro (kNoSample: the last one held).
  bool cycle(SensingLatency& est, double t, double dt, double t_enc, double t_gyro,
             std::mt19937_64& rng) {
    Eigen::Matrix<double, 6, 1> q_enc = q(t_enc);
    if (!still_) frozen_q_ = q_enc;
    q_enc = (q_enc / kTickRad).array().round().matrix() * kTickRad;
    std::normal_distribution<double> noise(0.0, 0.7 * kDeg);
    const bool gyro_new = !std::isnan(t_gyro);
    if (gyro_new) {
      g_ = head_rate(t_gyro - lag_s_) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    }
    return est.update(J_w_, q_enc, t - t_enc, g_, gyro_new, gyro_new ? 0.0 : dt, dt);
  }
  static constexpr double kNoSample = std::numeric_limits<double>::quiet_NaN();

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
  // L counts the boards' 1 ms before a joint moves on top of the gyro's lag behind the joints
  // (here read as soon as made), less half the samples' period.
  const double truth_s = gyro_lag_s + kBoardCycleS - SensingLatency::kSampleHoldFraction * kImuPeriod;
  EXPECT_NEAR(est.latency_s(), truth_s, 0.0015) << "measured " << est.measured_s();
  EXPECT_GT(est.correlation(), 0.8);
}

INSTANTIATE_TEST_SUITE_P(SensingLatency, KnownLag, ::testing::Values(0.0073, 0.0137, 0.0226, 0.0318),
                         [](const ::testing::TestParamInfo<double>& p) {
                           return "Lag" + std::to_string(static_cast<int>(std::lround(p.param * 1e6))) + "us";
                         });

// The loop's period does not enter L, only the samples' (with dt/2 in its place, a 200 Hz loop
// reading the samples as soon as made gave 2.5 ms more than a 100 Hz one).
TEST_P(KnownLag, IsRecoveredWithin1_5msAt200HzWithThe100HzImuAsAt100Hz) {
  const double gyro_lag_s = GetParam();
  constexpr double kDt200 = 0.005;
  SensingLatency est({}, kConfiguredS), at_100hz({}, kConfiguredS);
  TurningHead head(gyro_lag_s);
  std::mt19937_64 rng(3);
  double t = 0.024;
  for (int k = 0; k < 4000; ++k, t += kDt200) head.step(est, t, rng, kDt200, k % 2 == 0);
  run(at_100hz, head, 0.024, 20.0, rng);
  const double truth_s = gyro_lag_s + kBoardCycleS - SensingLatency::kSampleHoldFraction * kImuPeriod;
  EXPECT_NEAR(est.latency_s(), truth_s, 0.0015) << "measured " << est.measured_s();
  EXPECT_NEAR(est.latency_s(), at_100hz.latency_s(), 0.0005);
  EXPECT_GT(est.correlation(), 0.8);
}

/// 20 s of a 250 Hz loop from 1 s reading the 100 Hz samples 12 and 8 ms apart by turns (made
/// at 0, 10, 20 ms, read at 0, 12, 20 ms: they wait 0 and 2 ms), the encoders broadcast every
/// 5 ms. \return the samples' mean wait for the read, s.
constexpr double kDt250 = 0.004;
double run_250hz_loop(SensingLatency& est, TurningHead& head, std::mt19937_64& rng) {
  constexpr double kEncoderPeriod = 0.005;
  int made = 0;
  double waited_s = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double t = 1.0 + k * kDt250;
    const double t_enc = 1.0 + std::floor((k * kDt250 + 1e-9) / kEncoderPeriod) * kEncoderPeriod;
    double t_gyro = TurningHead::kNoSample;
    if (1.0 + made * kImuPeriod <= t + 1e-9) {
      t_gyro = 1.0 + made++ * kImuPeriod;
      waited_s += t - t_gyro;
    }
    head.cycle(est, t, kDt250, t_enc, t_gyro, rng);
  }
  return waited_s / made;
}

// Counted in arrivals, the correlation's lags were 8 or 12 ms wide by turns: the estimate was
// 1.2 and 2.9 ms high at 22.6 and 31.8 ms. On the samples' own times it is as good as the 100 Hz
// loop's over the same motion (whose error, -0.7 to -1 ms here, is this window's finite sum over
// three sines).
TEST_P(KnownLag, IsRecoveredAt250HzWithThe100HzImuAsAt100Hz) {
  const double gyro_lag_s = GetParam();
  SensingLatency est({}, kConfiguredS), at_100hz({}, kConfiguredS);
  TurningHead head(gyro_lag_s);
  std::mt19937_64 rng(3);
  const double waited_s = run_250hz_loop(est, head, rng);
  run(at_100hz, head, 1.0, 20.0, rng);
  // The convention counts from the loop's read, less half the samples' period: the mean wait
  // (1 ms) is in, the loop's period is not (with dt/2 the estimate was 3 ms above this).
  const double truth_s =
      gyro_lag_s + waited_s + kBoardCycleS - SensingLatency::kSampleHoldFraction * kImuPeriod;
  const double truth_100hz_s = gyro_lag_s + kBoardCycleS - SensingLatency::kSampleHoldFraction * kImuPeriod;
  EXPECT_NEAR(est.latency_s(), truth_s, 0.0015) << "measured " << est.measured_s();
  EXPECT_NEAR(est.latency_s() - truth_s, at_100hz.latency_s() - truth_100hz_s, 0.0005);
  EXPECT_GT(est.correlation(), 0.8);
}

TEST(SampleClock, ReadsEightAndTwelveMsApartGiveUniformTimes) {
  SampleClock clock;
  double worst_s = 0.0;
  for (int n = 0; n < 400; ++n) {
    if (n == 300) continue;  // a read missed: a period skipped, not a slower clock
    const double made = 0.5 + 0.01 * n;
    const double read = made + (n % 2 == 0 ? 0.0 : 0.002);
    EXPECT_EQ(clock.tick(read), n > 0);
    if (n > 100) worst_s = std::max(worst_s, std::abs(clock.time_s() - (made + 0.001)));
  }
  EXPECT_NEAR(clock.period_s(), 0.01, 1e-5);  // its ripple with the reads: +-2.5 us
  EXPECT_LT(worst_s, 0.00015);  // the reads' +-1 ms about their mean, left as +-0.1 ms
}

// Settled: the estimate has reached the correlation's clear peak, never while it still moves at
// its rate limit toward it, nor before the peak is clear.
TEST(SensingLatency, IsSettledOnlyOnceTheEstimateHasReachedThePeak) {
  SensingLatency est({}, kConfiguredS);
  TurningHead head(0.0226);
  std::mt19937_64 rng(5);
  double t = 0.024;
  bool moved_unsettled = false;
  for (int k = 0; k < 2000; ++k, t += kDt) {
    head.step(est, t, rng);
    const bool far = std::abs(est.measured_s() - est.latency_s()) > 0.001;
    if (far) moved_unsettled = moved_unsettled || !est.settled();
    EXPECT_FALSE(far && est.settled()) << "t " << t;
    EXPECT_FALSE(est.latency_s() == kConfiguredS && est.settled()) << "t " << t;
  }
  EXPECT_TRUE(moved_unsettled) << "the estimate never moved at its rate limit";
  EXPECT_TRUE(est.settled());
  est.restart();
  EXPECT_FALSE(est.settled());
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

// A non-finite J_w (inf or NaN in any one entry) gives no encoder rate: nothing is correlated.
TEST(SensingLatency, ANonFiniteJacobianCorrelatesNothing) {
  for (const double bad : {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()}) {
    for (int entry = 0; entry < 18; ++entry) {
      SensingLatency est({}, kConfiguredS);
      TurningHead head(0.015);
      head.set_J_w(entry % 3, entry / 3, bad);
      std::mt19937_64 rng(11);
      run(est, head, 0.024, 2.0, rng);
      EXPECT_EQ(est.samples(), 0u) << "entry " << entry << " = " << bad;
    }
  }
}

// restart() forgets the encoder rates too: afterwards it correlates as a new estimator does
// (a stale rate at a lag not yet refilled would enter that lag's correlation).
TEST(SensingLatency, RestartedCorrelatesAsNew) {
  SensingLatency restarted({}, kConfiguredS), fresh({}, kConfiguredS);
  TurningHead head(0.02);
  std::mt19937_64 rng(13);
  const double t = run(restarted, head, 0.024, 5.0, rng);
  restarted.restart();
  std::mt19937_64 rng_a(17), rng_b(17);
  run(restarted, head, t, 3.0, rng_a);
  run(fresh, head, t, 3.0, rng_b);
  ASSERT_GT(fresh.samples(), 100u);
  EXPECT_EQ(restarted.samples(), fresh.samples());
  EXPECT_EQ(restarted.correlation(), fresh.correlation());
  EXPECT_EQ(restarted.measured_s(), fresh.measured_s());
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
