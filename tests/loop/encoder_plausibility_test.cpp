// Encoder plausibility: limits with their margin (edges included), jumps against the joint's
// reach, the first frame ever, persistent rejection (also garbage interleaved with good frames),
// its recovery, and the re-anchoring of a re-zeroed encoder.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "loop/encoder_plausibility.hpp"

namespace gazestab::loop {
namespace {

using Verdict = EncoderPlausibility::Verdict;
constexpr Joint kJ = Joint::eyes_version;
constexpr std::int64_t kMs = 1'000'000;

struct Rig {
  RobotDescription robot = [] {
    RobotDescription r;
    for (auto& j : r.joints) {
      j.min_deg = -30.0;
      j.max_deg = 30.0;
      j.max_vel_deg_s = 100.0;
    }
    return r;
  }();
  EncoderPlausibilityParams params = [] {
    EncoderPlausibilityParams p;
    p.limit_margin_deg = 5.0;
    p.jump_factor = 2.0;
    p.jump_margin_deg = 1.0;
    p.reject_count = 3;
    p.settle_ns = 100 * kMs;
    return p;
  }();
  EncoderPlausibility check{robot, params};
  double q = 0.0;  ///< the last accepted position, as JointFeedback keeps it
  std::int64_t stamp = kNever;

  /// One frame at t_ms, stored as apply_frame would.
  Verdict frame(double q_deg, double t_ms) {
    const auto t = static_cast<std::int64_t>(t_ms * kMs);
    const auto v = check.judge(kJ, q_deg, t, q, stamp);
    if (v == Verdict::accept || v == Verdict::reanchored) {
      q = q_deg;
      stamp = t;
    }
    return v;
  }
};

TEST(EncoderPlausibility, FirstFrameEverIsJudgedOnlyByTheLimits) {
  Rig a;
  EXPECT_EQ(a.frame(29.0, 0), Verdict::accept);
  Rig b;
  EXPECT_EQ(b.frame(1e6, 0), Verdict::out_of_limits);
  EXPECT_EQ(b.stamp, kNever);
  EXPECT_EQ(b.frame(-20.0, 5), Verdict::accept);  // still the first accepted one: no jump check
}

TEST(EncoderPlausibility, LimitsPlusTheMarginExactlyAreAccepted) {
  Rig r;
  EXPECT_EQ(r.frame(35.0, 0), Verdict::accept);           // max + margin exactly
  EXPECT_EQ(r.frame(std::nextafter(35.0, 99.0), 1000), Verdict::out_of_limits);
  Rig low;
  EXPECT_EQ(low.frame(-35.0, 0), Verdict::accept);
  EXPECT_EQ(low.frame(std::nextafter(-35.0, -99.0), 1000), Verdict::out_of_limits);
  EXPECT_EQ(low.frame(std::numeric_limits<double>::quiet_NaN(), 2000), Verdict::out_of_limits);
  EXPECT_EQ(low.frame(std::numeric_limits<double>::infinity(), 3000), Verdict::out_of_limits);
  EXPECT_EQ(low.check.counters().out_of_limits, 3U);
  EXPECT_EQ(low.q, -35.0);  // nothing rejected was stored
}

TEST(EncoderPlausibility, AJumpIsMeasuredAgainstTheJointsReachBetweenTheStamps) {
  Rig r;
  ASSERT_EQ(r.frame(0.0, 0), Verdict::accept);
  // Same stamp: the margin only, exactly at it accepted.
  EXPECT_EQ(r.frame(1.0, 0), Verdict::accept);
  EXPECT_EQ(r.frame(std::nextafter(2.0, 9.0), 0), Verdict::jump);
  // 10 ms later: 100 deg/s x 2 x 0.01 s + 1 = 3 deg of reach.
  EXPECT_EQ(r.frame(1.0 + 3.0 * 1.01, 10), Verdict::jump);
  EXPECT_EQ(r.frame(1.0 - 3.0 * 0.99, 10), Verdict::accept);
  EXPECT_EQ(r.check.counters().jumps, 2U);
  EXPECT_FALSE(r.check.implausible(kJ));  // two lone rejections are not persistent (3 needed)
}

TEST(EncoderPlausibility, PersistentRejectionMakesTheJointImplausibleUntilItDrains) {
  Rig r;
  ASSERT_EQ(r.frame(0.0, 0), Verdict::accept);
  for (int k = 1; k <= 2; ++k) r.frame(1e5 * k, 5.0 * k);
  EXPECT_FALSE(r.check.implausible(kJ));
  r.frame(3e5, 15);
  EXPECT_TRUE(r.check.implausible(kJ));
  EXPECT_EQ(r.check.implausible_mask(), 1U << index(kJ));
  // The leaky count is capped at 2 x reject_count: six good frames drain it, and the joint is
  // plausible again once the settle time (100 ms) passed without a rejection too.
  for (int k = 0; k < 10; ++k) r.frame(1e6, 20 + k);
  const double last_rejection_ms = 29.0;
  int good = 0;
  double t = 30.0;
  for (; r.check.implausible(kJ); t += 1.0) {
    ASSERT_EQ(r.frame(0.0, t), Verdict::accept);
    ASSERT_LT(++good, 1000);
  }
  EXPECT_GE(good, 2 * r.params.reject_count);
  EXPECT_EQ(t - 1.0 - last_rejection_ms, 100.0);
}

TEST(EncoderPlausibility, GarbageInterleavedWithTheBoardsOwnFramesIsCaught) {
  Rig r;
  double t = 0.0;
  for (int k = 0; k < 40; ++k) {
    // The board every 5 ms; random positions twice as often (cangen -g 2).
    ASSERT_EQ(r.frame(0.0, t), Verdict::accept);
    EXPECT_NE(r.frame(-1e4 * (k + 1), t + 2), Verdict::accept);
    EXPECT_NE(r.frame(17.0 + (k % 7), t + 4), Verdict::accept);  // within the limits, but a jump
    t += 5.0;
  }
  EXPECT_TRUE(r.check.implausible(kJ));
  EXPECT_EQ(r.q, 0.0);
  EXPECT_EQ(r.check.counters().reanchors, 0U);
}

TEST(EncoderPlausibility, AReZeroedEncoderIsReAnchoredAfterTheSettleTime) {
  Rig r;
  ASSERT_EQ(r.frame(0.0, 0), Verdict::accept);
  // The encoder re-zeroes: -20 deg from one frame to the next, then moves slowly from there.
  double t = 5.0;
  double q = -20.0;
  Verdict v = r.frame(q, t);
  EXPECT_EQ(v, Verdict::jump);
  while (v == Verdict::jump) {
    t += 5.0;
    q += 0.05;
    v = r.frame(q, t);
    if (t > 10.0 + 5.0 * r.params.reject_count) {
      EXPECT_TRUE(r.check.implausible(kJ)) << t;
    }
    ASSERT_LT(t, 1000.0);
  }
  EXPECT_EQ(v, Verdict::reanchored);
  EXPECT_GE(t - 5.0, 100.0);  // not before the settle time
  EXPECT_LE(t - 5.0, 105.0);
  EXPECT_DOUBLE_EQ(r.q, q);
  EXPECT_EQ(r.check.counters().reanchors, 1U);
  EXPECT_EQ(r.check.last_reanchored(), kJ);
  EXPECT_TRUE(r.check.implausible(kJ));  // still safe until the count drains and a settle time passed
  const double reanchored_at = t;
  while (r.check.implausible(kJ)) {
    t += 5.0;
    q += 0.05;
    EXPECT_EQ(r.frame(q, t), Verdict::accept);
    ASSERT_LT(t, 1000.0);
  }
  EXPECT_EQ(t - reanchored_at, 100.0);
}

TEST(EncoderPlausibility, AValueOutsideTheLimitsIsNeverReAnchored) {
  Rig r;
  ASSERT_EQ(r.frame(0.0, 0), Verdict::accept);
  for (int k = 1; k < 200; ++k) ASSERT_EQ(r.frame(50.0, 5.0 * k), Verdict::out_of_limits);
  EXPECT_TRUE(r.check.implausible(kJ));
  EXPECT_EQ(r.check.counters().reanchors, 0U);
}

}  // namespace
}  // namespace gazestab::loop
