// The head axis lifecycle alone: enable sequence, confirmation, bounded retries, re-enabling.
#include "loop/board_lifecycle.hpp"

#include <array>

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

/// An observation of the axis heard at `t` answering GET_FIRMWARE_VERSION.
AxisObservation firmware_reply(std::int64_t t) {
  AxisObservation o;
  o.heard_ns = o.head_heard_ns = o.firmware_stamp_ns = t;
  return o;
}

/// Handshakes (GET_FIRMWARE_VERSION at `t`, answered 1 ms later) and sends the rest of the
/// sequence one frame per ms; returns the SET_CONTROL_MODE time.
std::int64_t send_sequence(BoardLifecycle& b, std::int64_t t) {
  EXPECT_EQ(b.state(), State::handshaking);
  EXPECT_EQ(b.pending(t), Frame::firmware_version);
  b.sent(Frame::firmware_version, t);
  EXPECT_EQ(b.pending(t + kMs), Frame::none);  // waiting for the reply
  b.update(firmware_reply(t + kMs), t + 2 * kMs);
  EXPECT_EQ(b.state(), State::enabling);
  t += 2 * kMs;
  for (std::size_t k = 1; k < BoardLifecycle::kEnableSequence.size(); ++k) {
    const Frame f = BoardLifecycle::kEnableSequence[k];
    EXPECT_EQ(b.pending(t), f);
    b.sent(f, t);
    t += kMs;
  }
  return t - kMs;
}

AxisObservation report(std::uint8_t mode, std::int64_t t) { return {mode, t, t, t}; }

TEST(BoardLifecycle, EnablesConfirmsAndStreams) {
  BoardLifecycle b;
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

/// Runs episodes of confirmation timeouts (the board answers the handshake, never the mode)
/// from `t` until the axis fails; returns the time it failed.
std::int64_t fail_episode(BoardLifecycle& b, const BoardLifecycleParams& p, std::int64_t t) {
  for (int attempt = 0; attempt <= p.max_retries; ++attempt) {
    EXPECT_EQ(b.state(), State::handshaking) << "attempt " << attempt;
    const std::int64_t set = send_sequence(b, t);
    b.update(report(kIdle, set + kMs), set + p.confirm_timeout_ns - 1);  // still idle, not yet late
    EXPECT_EQ(b.state(), State::confirming);
    t = set + p.confirm_timeout_ns;
    b.update(report(kIdle, set + kMs), t);
  }
  return t;
}

TEST(BoardLifecycle, RetriesAreBoundedThenFails) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  const std::int64_t t = fail_episode(b, p, 0);
  EXPECT_EQ(b.state(), State::failed);
  EXPECT_EQ(b.retries(), static_cast<std::uint32_t>(p.max_retries));
  EXPECT_EQ(b.restarts(BoardLifecycle::Restart::confirm_timeout), static_cast<std::uint32_t>(p.max_retries));
  EXPECT_EQ(b.failures(), 1U);
  EXPECT_EQ(b.pending(t + 1000 * kMs), Frame::none);
  b.update(report(kVelocity, t + kMs), t + 2 * kMs);  // backing off
  EXPECT_EQ(b.state(), State::failed);
}

TEST(BoardLifecycle, AFailedAxisIsRetriedAfterABoundedBackOffWhileHeard) {
  BoardLifecycleParams p;
  p.backoff_ns = 1000 * kMs;
  p.backoff_max_ns = 3000 * kMs;
  BoardLifecycle b(p);
  std::int64_t failed = fail_episode(b, p, 0);
  ASSERT_EQ(b.state(), State::failed);
  // Silent since it was given up: nothing to retry, however long.
  AxisObservation quiet = report(kIdle, failed - 10 * kMs);
  b.update(quiet, failed + 10 * p.backoff_ns);
  EXPECT_EQ(b.state(), State::failed);
  // Heard again (it came back by itself): a new episode once the back-off is over.
  BoardLifecycle c(p);
  failed = fail_episode(c, p, 0);
  c.update(report(kIdle, failed + kMs), failed + p.backoff_ns - 1);
  EXPECT_EQ(c.state(), State::failed);
  c.update(report(kIdle, failed + 2 * kMs), failed + p.backoff_ns);
  EXPECT_EQ(c.state(), State::handshaking);
  EXPECT_EQ(c.last_restart(), BoardLifecycle::Restart::back_off);
  EXPECT_EQ(c.restarts(BoardLifecycle::Restart::back_off), 1U);
  EXPECT_EQ(c.consecutive_failures(), 1U);
  // Fails again: the back-off doubles, up to its bound.
  failed = fail_episode(c, p, failed + p.backoff_ns);
  EXPECT_EQ(c.failures(), 2U);
  EXPECT_EQ(c.backoff_ns(), 2 * p.backoff_ns);
  c.update(report(kIdle, failed + kMs), failed + 2 * p.backoff_ns);
  ASSERT_EQ(c.state(), State::handshaking);
  failed = fail_episode(c, p, failed + 2 * p.backoff_ns);
  EXPECT_EQ(c.backoff_ns(), p.backoff_max_ns);
  c.update(report(kIdle, failed + kMs), failed + p.backoff_max_ns);
  ASSERT_EQ(c.state(), State::handshaking);
  // This time it enables: streaming, the failures and the back-off forgotten.
  const std::int64_t set = send_sequence(c, failed + p.backoff_max_ns + kMs);
  c.update(report(kVelocity, set + kMs), set + 2 * kMs);
  EXPECT_TRUE(c.streaming());
  EXPECT_EQ(c.consecutive_failures(), 0U);
  EXPECT_EQ(c.backoff_ns(), p.backoff_ns);
  EXPECT_EQ(c.reenables(), 0U);  // it never streamed before: a first enable
}

TEST(BoardLifecycle, AFailedAxisInHwFaultIsNotRetried) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  const std::int64_t failed = fail_episode(b, p, 0);
  b.update(report(kHwFault, failed + kMs), failed + 10 * p.backoff_ns);
  EXPECT_EQ(b.state(), State::failed);
}

TEST(BoardLifecycle, TheHandshakeWaitsForTheReplyAndIsAskedAgainOnTimeout) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  b.sent(Frame::firmware_version, 10 * kMs);
  b.update(firmware_reply(9 * kMs), 11 * kMs);  // from before the request: not an answer
  EXPECT_EQ(b.state(), State::handshaking);
  b.update(report(kIdle, 12 * kMs), 10 * kMs + p.handshake_timeout_ns - 1);
  EXPECT_EQ(b.state(), State::handshaking);
  EXPECT_EQ(b.pending(10 * kMs + p.handshake_timeout_ns - 1), Frame::none);  // still waiting
  b.update(report(kIdle, 13 * kMs), 10 * kMs + p.handshake_timeout_ns);
  EXPECT_EQ(b.restarts(BoardLifecycle::Restart::handshake_timeout), 1U);
  const std::int64_t again = 10 * kMs + p.handshake_timeout_ns + kMs;
  EXPECT_EQ(b.pending(again), Frame::firmware_version);
  b.sent(Frame::firmware_version, again);
  b.update(firmware_reply(again), again + kMs);
  EXPECT_EQ(b.state(), State::enabling);
  EXPECT_EQ(b.pending(again + kMs), Frame::vel_shift);
}

/// Streams from 0; returns the time of the confirming report.
std::int64_t stream(BoardLifecycle& b) {
  const std::int64_t set = send_sequence(b, 0);
  b.update(report(kVelocity, set + kMs), set + 2 * kMs);
  EXPECT_TRUE(b.streaming());
  return set + kMs;
}

TEST(BoardLifecycle, AResetIsSeenInEveryStateAndRestartsTheSequence) {
  const BoardLifecycleParams p;
  using R = BoardLifecycle::Restart;
  const std::int64_t gap = p.silent_timeout_ns + kMs;
  {  // enabling: its broadcasts stop and come again
    BoardLifecycle b(p);
    b.sent(Frame::firmware_version, 0);
    b.update(firmware_reply(kMs), 2 * kMs);
    ASSERT_EQ(b.state(), State::enabling);
    b.update(firmware_reply(kMs), kMs + gap);  // a cycle that sees it silent
    b.update(report(kIdle, kMs + gap), kMs + gap);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.last_restart(), R::broadcast_gap);
  }
  {  // enabling: another host handshakes with it (it rebooted)
    BoardLifecycle b(p);
    b.sent(Frame::firmware_version, 0);
    b.update(firmware_reply(kMs), 2 * kMs);
    b.update(firmware_reply(3 * kMs), 4 * kMs);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.last_restart(), R::firmware_reply);
  }
  {  // confirming: a gap
    BoardLifecycle b(p);
    const std::int64_t set = send_sequence(b, 0);
    ASSERT_EQ(b.state(), State::confirming);
    // A cycle that sees it silent since the firmware reply (1 ms), before the confirm timeout.
    b.update(AxisObservation{}, p.silent_timeout_ns + 2 * kMs);
    b.update(report(kIdle, set + gap), set + gap);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.last_restart(), R::broadcast_gap);
  }
  {  // streaming: a gap, even with every board silent meanwhile (all of them rebooted)
    BoardLifecycle b(p);
    const std::int64_t t = stream(b);
    b.update(report(kVelocity, t), t + gap);
    b.update(report(kVelocity, t + gap), t + gap);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.last_restart(), R::broadcast_gap);
  }
  {  // streaming: a stalled loop reads the queued frames late, with no silent cycle: no reset
    BoardLifecycle b(p);
    const std::int64_t t = stream(b);
    b.update(report(kVelocity, t + 10 * gap), t + 10 * gap);
    EXPECT_TRUE(b.streaming());
    EXPECT_EQ(b.last_restart(), R::none);
  }
  {  // streaming: back in idle (a reboot) without a gap we saw
    BoardLifecycle b(p);
    const std::int64_t t = stream(b);
    b.update(report(kIdle, t + 5 * kMs), t + 6 * kMs);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.last_restart(), R::mode_changed);
  }
  {  // streaming: an unsolicited firmware reply
    BoardLifecycle b(p);
    const std::int64_t t = stream(b);
    AxisObservation o = report(kVelocity, t);
    o.firmware_stamp_ns = t + 5 * kMs;
    b.update(o, t + 6 * kMs);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.last_restart(), R::firmware_reply);
    EXPECT_EQ(b.restarts(R::firmware_reply), 1U);
    // Enabled again: counted as a re-enable.
    const std::int64_t set = send_sequence(b, t + 10 * kMs);
    b.update(report(kVelocity, set + kMs), set + 2 * kMs);
    EXPECT_TRUE(b.streaming());
    EXPECT_EQ(b.reenables(), 1U);
  }
  {  // handshaking: a board that comes back simply answers the next request
    BoardLifecycle b(p);
    b.sent(Frame::firmware_version, 0);
    b.update(report(kIdle, gap), gap);
    EXPECT_EQ(b.state(), State::handshaking);
    EXPECT_EQ(b.retries(), 1U);  // the timeout, not a reset
    EXPECT_EQ(b.last_restart(), R::handshake_timeout);
  }
}

TEST(BoardLifecycle, ALateReplyToARetriedHandshakeIsNoReset) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  b.sent(Frame::firmware_version, 0);
  const std::int64_t retry = p.handshake_timeout_ns;
  b.update(AxisObservation{}, retry);  // unanswered: asked again
  ASSERT_EQ(b.pending(retry), Frame::firmware_version);
  b.sent(Frame::firmware_version, retry + kMs);
  // A starved loop reads both replies late, one cycle apart.
  b.update(firmware_reply(retry + 50 * kMs), retry + 50 * kMs);
  ASSERT_EQ(b.state(), State::enabling);
  b.update(firmware_reply(retry + 60 * kMs), retry + 60 * kMs);
  EXPECT_EQ(b.state(), State::enabling);
  EXPECT_EQ(b.restarts(BoardLifecycle::Restart::firmware_reply), 0U);
  // Every request is answered now: the next reply is another host's, a reset.
  b.update(firmware_reply(retry + 70 * kMs), retry + 70 * kMs);
  EXPECT_EQ(b.state(), State::handshaking);
  EXPECT_EQ(b.last_restart(), BoardLifecycle::Restart::firmware_reply);
}

TEST(BoardLifecycle, UnansweredRequestsAreForgottenAfterASecond) {
  const BoardLifecycleParams p;
  BoardLifecycle b(p);
  b.sent(Frame::firmware_version, 0);
  b.update(AxisObservation{}, p.handshake_timeout_ns);  // never answered: asked again
  const std::int64_t set = send_sequence(b, p.handshake_timeout_ns + kMs);
  b.update(report(kVelocity, set + kMs), set + 2 * kMs);
  ASSERT_TRUE(b.streaming());
  // Seconds later (the first request long forgotten) a new handshake, answered at once.
  const std::int64_t t = set + 3 * BoardLifecycle::kLateReplyNs;
  b.update(report(kVelocity, t), t);
  b.restart(BoardLifecycle::Restart::requested);
  const std::int64_t set2 = send_sequence(b, t + kMs);
  AxisObservation o = report(kVelocity, set2 + kMs);
  b.update(o, set2 + 2 * kMs);
  ASSERT_TRUE(b.streaming());
  // Another host's handshake soon after is a reset, not the old request's late answer.
  o.heard_ns = o.head_heard_ns = o.firmware_stamp_ns = set2 + 100 * kMs;
  b.update(o, set2 + 100 * kMs);
  EXPECT_EQ(b.state(), State::handshaking);
  EXPECT_EQ(b.last_restart(), BoardLifecycle::Restart::firmware_reply);
}

TEST(BoardLifecycle, ARequestedRestartIsANewEpisode) {
  BoardLifecycle b;
  stream(b);
  b.restart(BoardLifecycle::Restart::requested);
  EXPECT_EQ(b.state(), State::handshaking);
  EXPECT_EQ(b.episode_retries(), 0);
  EXPECT_EQ(b.restarts(BoardLifecycle::Restart::requested), 1U);
}

TEST(BoardLifecycle, AnotherModeWhileStreamingReEnables) {
  BoardLifecycle b;
  const std::int64_t set = send_sequence(b, 0);
  b.update(report(kVelocity, set + kMs), set + 5 * kMs);
  ASSERT_TRUE(b.streaming());
  b.update(report(kVelocity, set + 6 * kMs), set + 10 * kMs);  // a periodic STATUS: still fine
  EXPECT_TRUE(b.streaming());
  b.update(report(kPosition, set + 20 * kMs), set + 21 * kMs);
  EXPECT_EQ(b.state(), State::handshaking);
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
  EXPECT_EQ(b.state(), State::handshaking);
  EXPECT_EQ(b.retries(), 1U);
}

/// What report_of and the head's counters read from an axis.
auto observable(const BoardLifecycle& b) {
  std::array<std::uint32_t, BoardLifecycle::kRestartKinds + 6> v{};
  for (int k = 0; k < BoardLifecycle::kRestartKinds; ++k) {
    v[static_cast<std::size_t>(k)] = b.restarts(static_cast<BoardLifecycle::Restart>(k));
  }
  v[BoardLifecycle::kRestartKinds] = static_cast<std::uint32_t>(b.state());
  v[BoardLifecycle::kRestartKinds + 1] = static_cast<std::uint32_t>(b.last_restart());
  v[BoardLifecycle::kRestartKinds + 2] = b.retries();
  v[BoardLifecycle::kRestartKinds + 3] = b.reenables();
  v[BoardLifecycle::kRestartKinds + 4] = b.failures();
  v[BoardLifecycle::kRestartKinds + 5] = b.consecutive_failures();
  return v;
}

TEST(BoardLifecycle, TheChangeCountMovesExactlyWhenTheReportOrACountDoes) {
  BoardLifecycleParams p;
  p.max_retries = 1;
  BoardLifecycle b(p);
  int moves = 0;
  const auto check = [&](auto&& step) {
    const auto before = observable(b);
    const auto changes = b.changes();
    step();
    EXPECT_EQ(observable(b) != before, b.changes() != changes) << "step " << moves;
    moves += b.changes() != changes;
  };
  std::int64_t t = 0;
  for (int episode = 0; episode < 2; ++episode) {  // handshake, enable, confirm; then a reset
    check([&] { b.sent(Frame::firmware_version, t); });
    check([&] { b.update(firmware_reply(t + kMs), t + 2 * kMs); });
    t += 2 * kMs;
    for (std::size_t k = 1; k < BoardLifecycle::kEnableSequence.size(); ++k, t += kMs) {
      check([&] { b.sent(BoardLifecycle::kEnableSequence[k], t); });
    }
    check([&] { b.update(report(kVelocity, t), t + kMs); });
    check([&] { b.update(report(kVelocity, t), t + 2 * kMs); });  // streaming on: nothing moves
    t += 10 * kMs;
    check([&] { b.update(report(kPosition, t), t); });  // another host's mode: a restart
  }
  check([&] { b.sent(Frame::firmware_version, t); });
  t += p.handshake_timeout_ns;
  check([&] { b.update(AxisObservation{}, t); });  // unanswered, the episode's retry spent: failed
  ASSERT_EQ(b.state(), State::failed);
  check([&] { b.update(firmware_reply(t + p.backoff_ns), t + p.backoff_ns); });  // back-off over
  check([&] { b.restart(BoardLifecycle::Restart::requested); });
  EXPECT_EQ(moves, 11);  // 4 per episode, the failure, the back-off, the request
}

}  // namespace
}  // namespace gazestab::loop
