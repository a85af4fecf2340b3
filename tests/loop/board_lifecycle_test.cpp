// The head axis lifecycle alone: enable sequence, confirmation, bounded retries, re-enabling.
#include "loop/board_lifecycle.hpp"

#include <gtest/gtest.h>

#include "icub_can/icub_can_protocol.hpp"

namespace gazestab::loop {
namespace {

using State = BoardLifecycle::State;
using Frame = BoardLifecycle::Frame;

constexpr std::int64_t kMs = 1'000'000;
constexpr auto kVelocity = static_cast<std::uint8_t>(icub_can::ControlMode::velocity);
constexpr auto kPosition = static_cast<std::uint8_t>(icub_can::ControlMode::position);
constexpr auto kIdle = static_cast<std::uint8_t>(icub_can::ControlMode::idle);
constexpr auto kHwFault = static_cast<std::uint8_t>(icub_can::ControlMode::hwFault);

/// Sends the whole enable sequence, one frame per ms from `t`; returns the SET_CONTROL_MODE time.
std::int64_t send_sequence(BoardLifecycle& b, std::int64_t t) {
  for (const Frame f : BoardLifecycle::kEnableSequence) {
    EXPECT_EQ(b.pending(t), f);
    b.sent(f, t);
    t += kMs;
  }
  return t - kMs;
}

AxisObservation report(std::uint8_t mode, std::int64_t t) { return {mode, t, t, t}; }

TEST(BoardLifecycle, EnablesConfirmsAndStreams) {
  BoardLifecycle b;
  EXPECT_EQ(b.state(), State::enabling);
  const std::int64_t set = send_sequence(b, 0);
  EXPECT_EQ(b.state(), State::confirming);
  EXPECT_EQ(b.pending(set + kMs), Frame::none);  // the STATUS broadcast is due first
  b.update(report(kVelocity, set + 3 * kMs), set + 10 * kMs);
  EXPECT_EQ(b.state(), State::streaming);
  EXPECT_EQ(b.retries(), 0U);
  EXPECT_EQ(b.pending(set + 20 * kMs), Frame::none);
}

TEST(BoardLifecycle, AReportOlderThanTheSetDoesNotConfirm) {
  BoardLifecycle b;
  const std::int64_t set = send_sequence(b, 100 * kMs);
  b.update(report(kVelocity, set - kMs), set + 10 * kMs);  // from before: says nothing
  EXPECT_EQ(b.state(), State::confirming);
}

TEST(BoardLifecycle, AsksTheModeOnceWhenNoReportCame) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  const std::int64_t set = send_sequence(b, 0);
  EXPECT_EQ(b.pending(set + p.mode_query_delay_ns - 1), Frame::none);
  EXPECT_EQ(b.pending(set + p.mode_query_delay_ns), Frame::get_control_mode);
  b.sent(Frame::get_control_mode, set + p.mode_query_delay_ns);
  EXPECT_EQ(b.pending(set + p.mode_query_delay_ns + kMs), Frame::none);
  b.update(report(kVelocity, set + p.mode_query_delay_ns + 2 * kMs), set + p.mode_query_delay_ns + 10 * kMs);
  EXPECT_EQ(b.state(), State::streaming);
}

TEST(BoardLifecycle, ARefusedSendStaysPending) {
  BoardLifecycle b;
  EXPECT_EQ(b.pending(0), Frame::firmware_version);
  // not sent(): the same frame next slot
  EXPECT_EQ(b.pending(10 * kMs), Frame::firmware_version);
  b.sent(Frame::vel_shift, 10 * kMs);  // not the pending one: ignored
  EXPECT_EQ(b.pending(20 * kMs), Frame::firmware_version);
}

TEST(BoardLifecycle, RetriesAreBoundedThenFails) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  std::int64_t t = 0;
  for (int attempt = 0; attempt <= p.max_retries; ++attempt) {
    ASSERT_EQ(b.state(), State::enabling) << "attempt " << attempt;
    const std::int64_t set = send_sequence(b, t);
    b.update(report(kIdle, set + kMs), set + p.confirm_timeout_ns - 1);  // still idle, not yet late
    EXPECT_EQ(b.state(), State::confirming);
    t = set + p.confirm_timeout_ns;
    b.update(report(kIdle, set + kMs), t);
  }
  EXPECT_EQ(b.state(), State::failed);
  EXPECT_EQ(b.retries(), static_cast<std::uint32_t>(p.max_retries));
  EXPECT_EQ(b.pending(t + 1000 * kMs), Frame::none);
  b.update(report(kVelocity, t + kMs), t + 2 * kMs);  // terminal
  EXPECT_EQ(b.state(), State::failed);
}

TEST(BoardLifecycle, AnotherModeWhileStreamingReEnables) {
  BoardLifecycle b;
  const std::int64_t set = send_sequence(b, 0);
  b.update(report(kVelocity, set + kMs), set + 5 * kMs);
  ASSERT_TRUE(b.streaming());
  b.update(report(kVelocity, set + 6 * kMs), set + 10 * kMs);  // a periodic STATUS: still fine
  EXPECT_TRUE(b.streaming());
  b.update(report(kPosition, set + 20 * kMs), set + 21 * kMs);
  EXPECT_EQ(b.state(), State::enabling);
  EXPECT_EQ(b.retries(), 1U);
  EXPECT_EQ(b.episode_retries(), 1);
  const std::int64_t set2 = send_sequence(b, set + 30 * kMs);
  b.update(report(kVelocity, set2 + kMs), set2 + 2 * kMs);
  EXPECT_TRUE(b.streaming());
  EXPECT_EQ(b.episode_retries(), 0);  // streaming refills the budget
  EXPECT_EQ(b.retries(), 1U);
}

TEST(BoardLifecycle, AFaultIsNotReEnabled) {
  BoardLifecycle b;
  const std::int64_t set = send_sequence(b, 0);
  b.update(report(kVelocity, set + kMs), set + 2 * kMs);
  b.update(report(kHwFault, set + 3 * kMs), set + 4 * kMs);
  EXPECT_TRUE(b.streaming());  // the controller reports the fault; only forceIdle clears it
  EXPECT_EQ(b.retries(), 0U);
}

TEST(BoardLifecycle, ASilentStreamingAxisIsReEnabled) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  const std::int64_t set = send_sequence(b, 0);
  b.update(report(kVelocity, set + kMs), set + 2 * kMs);
  AxisObservation obs = report(kVelocity, set + kMs);
  obs.heard_ns = set + 100 * kMs;  // its last POSITION
  // The whole head silent (a stalled loop, an unplugged bus): nobody is re-enabled.
  obs.head_heard_ns = obs.heard_ns;
  b.update(obs, obs.heard_ns + 10 * p.silent_timeout_ns);
  EXPECT_TRUE(b.streaming());
  // The other boards keep talking: this one is silent.
  obs.head_heard_ns = obs.heard_ns + p.silent_timeout_ns;
  b.update(obs, obs.head_heard_ns + kMs);
  EXPECT_TRUE(b.streaming());
  obs.head_heard_ns = obs.heard_ns + p.silent_timeout_ns + 1;
  b.update(obs, obs.head_heard_ns + kMs);
  EXPECT_EQ(b.state(), State::enabling);
  EXPECT_EQ(b.retries(), 1U);
}

}  // namespace
}  // namespace gazestab::loop
