// The head I/O layer in lockstep with the simulated head: the boards are enabled from the loop's
// first cycles, a lost frame is recovered, a board that never answers is given up after bounded
// retries, a board switched away mid-run is zeroed and re-enabled, and failed sends are counted.
#include <gtest/gtest.h>

#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

using loop::BoardLifecycle;
using State = BoardLifecycle::State;

constexpr std::uint8_t kVelocityMove = 28;
constexpr std::uint8_t kSetControlMode = 9;

std::uint8_t command_of(const hal::CanFrame& f) { return f.data[0] & 0x7F; }
std::uint8_t dest_of(const hal::CanFrame& f) { return f.id & 0x0F; }
std::uint8_t axis_of(const hal::CanFrame& f) { return f.data[0] >> 7; }
std::int16_t speed_of(const hal::CanFrame& f) { return static_cast<std::int16_t>(f.data[1] | f.data[2] << 8); }

bool is_to(const hal::CanFrame& f, const icub_can::AxisAddress& at) {
  return (f.id & 0x700) == 0 && dest_of(f) == at.address && axis_of(f) == at.axis;
}
bool is_set_velocity_mode(const hal::CanFrame& f) {
  return command_of(f) == kSetControlMode && f.dlc == 2 &&
         f.data[1] == static_cast<std::uint8_t>(icub_can::ControlMode::velocity);
}

/// kFF (no IMU phases) with the torso starting to move early, so the head has work to do soon.
struct Rig {
  app::Settings s = kff_settings();
  sim::TorsoScript script = early_torso_motion();
  /// The simulated head as configured, changed by `tweak` (e.g. the protocol ack required).
  explicit Rig(void (*tweak)(sim::SimParams&) = nullptr)
      : sim{s.robot, s.controller, sim_params(s, tweak), 2, script} {}
  static sim::SimParams sim_params(const app::Settings& s, void (*tweak)(sim::SimParams&)) {
    auto p = app::to_sim_params(s, 0);
    if (tweak != nullptr) tweak(p);
    return p;
  }
  sim::LockstepSim sim;
  FaultyTransport faulty{sim.transport()};
  JointMap map{s.robot};

  std::int64_t period_ns() const { return sim.period_ns(); }
  const loop::GazeController& controller() { return sim.controller(); }
  icub_can::AxisAddress address(Joint j) const { return map.address_of(j); }
  /// Cycles for one pass of every head axis' enable sequence at the paced rate.
  int sequence_cycles() const {
    return kNumHeadJoints * static_cast<int>(BoardLifecycle::kEnableSequence.size()) /
           s.controller.setup_frames_per_cycle;
  }
  bool streaming() { return controller().report().safe == loop::SafeReason::none; }
};

constexpr int kNeckYaw = 2;  // head joint index

TEST(HeadIo, EnablesTheBoardsFromTheFirstCyclesPaced) {
  Rig rig;
  int setup_frames = 0;
  int max_per_cycle = 0;
  int this_cycle = 0;
  int head_bcast_policies = 0;  // POSITION and STATUS back on, whatever turned them off
  rig.faulty.on_send = [&](const hal::CanFrame& f) {
    this_cycle += command_of(f) != kVelocityMove;
    const std::uint32_t mask = std::uint32_t{f.data[1]} | std::uint32_t{f.data[2]} << 8U |
                               std::uint32_t{f.data[3]} << 16U | std::uint32_t{f.data[4]} << 24U;
    head_bcast_policies += command_of(f) == 73 && f.dlc == 5 && mask == icub_can::BCAST_HEAD_DEFAULT;
  };
  int cycles = 0;
  while (!rig.streaming()) {
    this_cycle = 0;
    rig.sim.step(rig.faulty);
    setup_frames += this_cycle;
    max_per_cycle = std::max(max_per_cycle, this_cycle);
    ASSERT_LT(++cycles, 100) << "not streaming after 1 s";
  }
  EXPECT_LE(max_per_cycle, rig.s.controller.setup_frames_per_cycle);
  // No retry, no query: every STATUS arrived.
  EXPECT_EQ(setup_frames, kNumHeadJoints * static_cast<int>(BoardLifecycle::kEnableSequence.size()));
  EXPECT_EQ(head_bcast_policies, kNumHeadJoints);
  // One sequence pass plus the last board's STATUS and one cycle to see it.
  EXPECT_LE(cycles, rig.sequence_cycles() + 2);
  std::printf("[ start-up ] streaming after %d cycles (%.0f ms)\n", cycles,
              cycles * static_cast<double>(rig.period_ns()) * 1e-6);
  EXPECT_EQ(rig.controller().counters().io.board_retries, 0U);
}

TEST(HeadIo, ALostSetControlModeIsRecovered) {
  Rig rig;
  const auto neck_yaw = rig.address(Joint::neck_yaw);
  int lost = 0;
  rig.faulty.lose_send = [&](const hal::CanFrame& f) {
    if (lost == 0 && is_to(f, neck_yaw) && is_set_velocity_mode(f)) return ++lost == 1;
    return false;
  };
  std::vector<std::int16_t> neck_yaw_speeds;
  rig.faulty.on_send = [&](const hal::CanFrame& f) {
    if (is_to(f, neck_yaw) && command_of(f) == kVelocityMove) neck_yaw_speeds.push_back(speed_of(f));
  };
  // The bound from the retry period: the first pass of every sequence, the confirmation
  // timeout after the lost SET_CONTROL_MODE, a second pass (at worst behind every other axis'
  // pending frames) and a few cycles for the STATUS broadcast and its cycle.
  const auto& boards = rig.s.controller.boards;
  const std::int64_t bound_ns =
      (2 * rig.sequence_cycles() + 4) * rig.period_ns() + boards.confirm_timeout_ns;
  const std::int64_t start = rig.sim.time_ns();
  while (rig.sim.time_ns() - start < bound_ns && !rig.streaming()) rig.sim.step(rig.faulty);
  ASSERT_EQ(lost, 1);
  ASSERT_TRUE(rig.streaming()) << "not streaming within " << bound_ns / 1'000'000 << " ms: "
                               << loop::to_string(rig.controller().report().safe);
  std::printf("[ recovered ] streaming %.0f ms after start (bound %.0f ms)\n",
              static_cast<double>(rig.sim.time_ns() - start) * 1e-6, static_cast<double>(bound_ns) * 1e-6);
  EXPECT_EQ(rig.controller().phase(), loop::Phase::running);
  for (int i = 0; i < kNumHeadJoints; ++i) EXPECT_EQ(rig.controller().io().board(i).state(), State::streaming);
  EXPECT_EQ(rig.controller().counters().io.board_retries, 1U);
  EXPECT_EQ(rig.controller().io().board(kNeckYaw).retries(), 1U);
  EXPECT_EQ(rig.sim.head().boards().mode(Joint::neck_yaw), icub_can::ControlMode::velocity);
  // The torso is turning: the neck yaw references that go out are not zero.
  neck_yaw_speeds.clear();
  for (int i = 0; i < 20; ++i) rig.sim.step(rig.faulty);
  ASSERT_FALSE(neck_yaw_speeds.empty());
  EXPECT_NE(neck_yaw_speeds.back(), 0);
  EXPECT_EQ(rig.controller().report().safe, loop::SafeReason::none);
}

TEST(HeadIo, ABoardThatNeverAnswersBacksOffAndIsEnabledWhenItAnswersAgain) {
  Rig rig;
  const auto version = rig.address(Joint::eyes_version);  // board 3: eyes version and vergence
  bool lost = true;  // every frame to board 3 lost (it broadcasts, it hears nothing)
  rig.faulty.lose_send = [&](const hal::CanFrame& f) {
    return lost && (f.id & 0x700) == 0 && dest_of(f) == version.address;
  };
  int requests = 0;  // GET_FIRMWARE_VERSION to board 3
  rig.faulty.on_send = [&](const hal::CanFrame& f) {
    if ((f.id & 0x700) == 0 && dest_of(f) == version.address && command_of(f) == 91) ++requests;
  };
  const int max_retries = rig.s.controller.boards.max_retries;
  while (rig.sim.time_s() < 6.0) {
    const auto& r = rig.sim.step(rig.faulty);
    for (const float v : r.cmd_deg_s) ASSERT_EQ(v, 0.0f) << "t " << rig.sim.time_s();
  }
  const auto& io = rig.controller().counters().io;
  // Episodes of 1 + max_retries handshakes each: at 0, after 1 s and after 2 s of back-off (the
  // next waits 4 s), two axes.
  EXPECT_EQ(io.boards_failed, 6U);
  EXPECT_EQ(io.board_backoff_retries, 4U);
  EXPECT_EQ(io.board_handshake_timeouts, 6U * static_cast<unsigned>(max_retries));
  EXPECT_EQ(requests, 6 * (1 + max_retries));
  EXPECT_EQ(io.board_resets_detected, 0U);
  EXPECT_EQ(rig.controller().io().board(4).state(), State::failed);
  EXPECT_EQ(rig.controller().io().board(0).state(), State::streaming);
  EXPECT_EQ(rig.controller().report().safe, loop::SafeReason::board_failed);
  // The board hears again (finding 2: boards that return by themselves): after the back-off,
  // enabled without a restart of the daemon.
  lost = false;
  const auto& boards = rig.s.controller.boards;
  const double bound_s = 6.0 + 4.0 * static_cast<double>(boards.backoff_ns) * 1e-9 + 1.0;
  while (rig.sim.time_s() < bound_s && !rig.streaming()) rig.sim.step(rig.faulty);
  EXPECT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
  std::printf("[ back-off ] streaming again at %.2f s\n", rig.sim.time_s());
  EXPECT_EQ(rig.controller().io().board(4).state(), State::streaming);
  EXPECT_EQ(rig.sim.head().boards().mode(Joint::eyes_version), icub_can::ControlMode::velocity);
}

TEST(HeadIo, ABoardThatGoesSilentMidRunIsRetriedThenGivenUp) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  // Board 3 (eyes version, vergence) goes quiet; boards 1 and 2 keep talking.
  rig.faulty.lose_receive = [](const hal::CanFrame& f) { return ((f.id >> 4) & 0x0F) == 3; };
  const int max_retries = rig.s.controller.boards.max_retries;
  while (rig.sim.time_s() < 6.0) {
    const auto& r = rig.sim.step(rig.faulty);
    if (rig.sim.time_s() > 1.5 + 0.1) {
      for (const float v : r.cmd_deg_s) ASSERT_EQ(v, 0.0f) << "t " << rig.sim.time_s();
    }
  }
  const auto& io = rig.controller().counters().io;
  EXPECT_EQ(io.board_retries, 2U * static_cast<unsigned>(max_retries));  // the silence, then each timeout
  EXPECT_EQ(io.boards_failed, 2U);
  EXPECT_EQ(rig.controller().io().board(4).state(), State::failed);
  EXPECT_EQ(rig.controller().io().board(2).state(), State::streaming);
  EXPECT_NE(rig.controller().report().safe, loop::SafeReason::none);
}

TEST(HeadIo, ABoardSwitchedAwayMidRunIsZeroedAndReEnabled) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  ASSERT_NE(rig.controller().report().cmd_deg_s[kNeckYaw], 0.0f);  // the torso is turning
  // Another host puts neck yaw into position mode.
  rig.sim.transport().can_send(
      icub_can::encode_set_control_mode(rig.address(Joint::neck_yaw), icub_can::ControlMode::position));
  const auto& first = rig.sim.step(rig.faulty);
  EXPECT_EQ(first.safe, loop::SafeReason::board_not_in_velocity);
  for (const float v : first.cmd_deg_s) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(rig.controller().io().board(kNeckYaw).state(), State::handshaking);
  EXPECT_EQ(rig.controller().io().board(kNeckYaw).last_restart(), BoardLifecycle::Restart::mode_changed);
  // Re-enabled: one sequence for one axis, its STATUS, one cycle.
  const int limit = static_cast<int>(BoardLifecycle::kEnableSequence.size()) + 3;
  int cycles = 1;
  while (!rig.streaming() && cycles < limit) {
    rig.sim.step(rig.faulty);
    ++cycles;
  }
  EXPECT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
  EXPECT_LE(cycles, limit);
  EXPECT_EQ(rig.controller().counters().io.board_retries, 1U);
  EXPECT_EQ(rig.sim.head().boards().mode(Joint::neck_yaw), icub_can::ControlMode::velocity);
  rig.sim.step(rig.faulty);
  EXPECT_NE(rig.controller().report().cmd_deg_s[kNeckYaw], 0.0f);
}

// Seen in the soak: a random frame (or another host) turned a board's POSITION broadcasts off;
// re-enabling without SET_BCAST_POLICY left it silent, re-enabled about once a second for ever.
TEST(HeadIo, ABoardWhosePositionBroadcastsWereTurnedOffGetsThemBack) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  rig.sim.transport().can_send(icub_can::encode_set_bcast_policy(
      rig.address(Joint::neck_yaw), icub_can::bcast_bit(icub_can::PeriodicType::STATUS)));
  rig.sim.run_until(3.0);  // the silence seen, the board re-enabled
  const auto& yaw = rig.controller().io().board(kNeckYaw);
  EXPECT_EQ(yaw.restarts(BoardLifecycle::Restart::silent), 1U);
  const auto retries = yaw.retries();
  rig.sim.run_until(5.0);
  EXPECT_EQ(yaw.retries(), retries) << "silent again: its broadcasts were not restored";
  EXPECT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
}

// The soak's stall of 2026-12-22: a random burst turned a torso board's POSITION broadcasts off.
// We only listen to the torso, but without its encoders nothing can be stabilized: the torso
// boards are asked for their broadcasts again (and nothing else) while they are silent.
TEST(HeadIo, ASniffedTorsoBoardWhoseBroadcastsWereTurnedOffGetsThemBack) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  rig.sim.transport().can_send(icub_can::encode_set_bcast_policy(
      rig.address(Joint::torso_yaw), icub_can::bcast_bit(icub_can::PeriodicType::STATUS)));
  bool went_stale = false;
  double back_s = 0.0;
  while (rig.sim.time_s() < 4.0) {
    const auto& r = rig.sim.step(rig.faulty);
    went_stale |= r.safe == loop::SafeReason::stale_encoders;
    if (went_stale && back_s == 0.0 && r.safe == loop::SafeReason::none) back_s = rig.sim.time_s();
  }
  EXPECT_TRUE(went_stale) << "the torso's broadcasts were not turned off";
  EXPECT_GT(back_s, 1.5);
  EXPECT_LT(back_s, 1.5 + 1.5) << "not back within a retry period and the encoder timeout";
  EXPECT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
  EXPECT_GE(rig.controller().io().counters().torso_bcast_requests, 1U);
}

TEST(HeadIo, BoardsPowerCycledMidRunAreReEnabledWithTheirScale) {
  Rig rig([](sim::SimParams& p) { p.boards.require_protocol_ack = true; });
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  // Every board off for 500 ms, then back at its firmware defaults: idle, shift 4, 2000 ms, no ack.
  const std::int64_t reset_ns = rig.sim.time_ns();
  rig.sim.transport().head().reset_boards(true, 500);
  const std::int64_t stale_ns = rig.s.controller.encoder_timeout_ns + rig.period_ns();
  while (rig.sim.time_ns() < reset_ns + 500'000'000) {
    const auto& r = rig.sim.step(rig.faulty);
    if (rig.sim.time_ns() - reset_ns > stale_ns) {
      ASSERT_NE(r.safe, loop::SafeReason::none) << "t " << rig.sim.time_s();
      for (const float v : r.cmd_deg_s) ASSERT_EQ(v, 0.0f);
    }
  }
  ASSERT_EQ(rig.sim.head().boards().vel_shift(Joint::neck_yaw), icub_can::FIRMWARE_VEL_SHIFT);
  // Back: each axis sees its broadcasts come again and is handshaken and enabled anew.
  const std::int64_t back_ns = rig.sim.time_ns();
  while (!rig.streaming() && rig.sim.time_ns() - back_ns < 1'000'000'000) {
    const auto& r = rig.sim.step(rig.faulty);
    if (r.safe == loop::SafeReason::none) break;
    for (const float v : r.cmd_deg_s) ASSERT_EQ(v, 0.0f);
  }
  ASSERT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
  std::printf("[ power cycle ] streaming %.0f ms after the boards came back\n",
              static_cast<double>(rig.sim.time_ns() - back_ns) * 1e-6);
  const auto& io = rig.controller().counters().io;
  EXPECT_EQ(io.board_resets_detected, static_cast<unsigned>(kNumHeadJoints));
  EXPECT_EQ(io.board_reenables, static_cast<unsigned>(kNumHeadJoints));
  EXPECT_EQ(io.boards_failed, 0U);
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto j = static_cast<Joint>(kNumTorsoJoints + i);
    EXPECT_EQ(rig.sim.head().boards().vel_shift(j), rig.s.robot.joint(j).can.vel_shift) << name(j);
    EXPECT_EQ(rig.controller().io().board(i).last_restart(), BoardLifecycle::Restart::broadcast_gap);
  }
}

TEST(HeadIo, BoardsBackAtTheFirmwareScaleUnseenAreCaughtByThePlausibilityMonitor) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  // Finding 1: the boards restart with their power-on defaults (shift 4 where the description
  // says 8) and another process puts them back into velocity mode at once; the STATUS that
  // follows says velocity, no broadcast is missed: the lifecycle has nothing to see.
  rig.sim.transport().head().reset_boards(true, 0);
  for (int i = 0; i < kNumHeadJoints; ++i) {
    rig.sim.transport().can_send(icub_can::encode_set_control_mode(
        rig.address(static_cast<Joint>(kNumTorsoJoints + i)), icub_can::ControlMode::velocity));
  }
  const std::int64_t reset_ns = rig.sim.time_ns();
  const double yaw0 = rig.sim.head().q()(index(Joint::neck_yaw)) * 180.0 / M_PI;
  double travel_deg = 0.0;
  while (rig.controller().report().safe != loop::SafeReason::implausible_motion &&
         rig.sim.time_ns() - reset_ns < 1'000'000'000) {
    rig.sim.step(rig.faulty);
    travel_deg = std::max(travel_deg, std::abs(rig.sim.head().q()(index(Joint::neck_yaw)) * 180.0 / M_PI - yaw0));
  }
  ASSERT_EQ(rig.controller().report().safe, loop::SafeReason::implausible_motion);
  const double caught_s = static_cast<double>(rig.sim.time_ns() - reset_ns) * 1e-9;
  const auto& trip = rig.controller().io().state().implausible;
  std::printf("[ 16x ] caught after %.0f ms on %s (%.1f deg/s measured, %.1f expected); neck yaw moved %.1f deg\n",
              caught_s * 1e3, std::string(name(static_cast<Joint>(kNumTorsoJoints + trip.head_joint))).c_str(),
              static_cast<double>(trip.measured_deg_s), static_cast<double>(trip.expected_deg_s), travel_deg);
  // The torso pauses at first (the neck is not commanded, nothing to judge); once it turns, the
  // trip comes within a few cycles: the neck yaw has moved a few degrees, its limit is 50 away.
  EXPECT_LT(caught_s, 1.0);
  EXPECT_LT(travel_deg, 10.0);
  for (const float v : rig.controller().report().cmd_deg_s) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(rig.controller().counters().io.implausible_motion_trips, 1U);
  // Every head board re-enabled (the slowly commanded joints hide their 16x inside the
  // tolerance): the configured shift again on each, streaming again.
  while (!rig.streaming() && rig.sim.time_ns() - reset_ns < 2'000'000'000) rig.sim.step(rig.faulty);
  EXPECT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const Joint j = static_cast<Joint>(kNumTorsoJoints + i);
    EXPECT_EQ(rig.sim.head().boards().vel_shift(j), rig.s.robot.joint(j).can.vel_shift) << name(j);
  }
  // No further trip, and no neck joint runs away.
  while (rig.sim.time_s() < 6.0) {
    rig.sim.step(rig.faulty);
    for (int i = 0; i < 3; ++i) {
      const double q = std::abs(rig.sim.head().q()(index(Joint::neck_pitch) + i) * 180.0 / M_PI);
      ASSERT_LT(q, 45.0) << i << " at " << rig.sim.time_s();  // no neck joint reaches its limit
    }
  }
  EXPECT_EQ(rig.controller().counters().io.implausible_motion_trips, 1U);
  std::printf("[ 16x ] %u trips by 6 s\n", static_cast<unsigned>(rig.controller().counters().io.implausible_motion_trips));
}

/// Runs the rig to `t_s` and returns the plausibility monitor's trips.
std::uint64_t trips_until(Rig& rig, double t_s) {
  while (rig.sim.time_s() < t_s) {
    rig.sim.step(rig.faulty);
    EXPECT_NE(rig.controller().report().safe, loop::SafeReason::implausible_motion) << rig.sim.time_s();
  }
  return rig.controller().counters().io.implausible_motion_trips;
}

TEST(HeadIo, ThePlausibilityMonitorDoesNotTripOnTheNominalPlant) {
  Rig rig;
  EXPECT_EQ(trips_until(rig, 20.0), 0U);
}

TEST(HeadIo, ThePlausibilityMonitorDoesNotTripOnAPlant30PercentOffTheModel) {
  for (const double f : {0.7, 1.3}) {
    static double factor = 1.0;
    factor = f;
    Rig rig([](sim::SimParams& p) {
      for (auto* d : {&p.neck, &p.eyes}) {
        d->gain *= factor;
        d->Tw_s *= factor;
        d->zeta /= factor;
        d->dead_time_s *= factor;
      }
    });
    EXPECT_EQ(trips_until(rig, 20.0), 0U) << "plant x" << f;
  }
}

TEST(HeadIo, AnotherHostCommandingTheEyesStopsUsUntilItIsQuiet) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.streaming());
  const auto version = rig.address(Joint::eyes_version);
  int ours_to_eyes = 0;
  rig.faulty.on_send = [&](const hal::CanFrame& f) {
    if (command_of(f) == kVelocityMove && dest_of(f) == version.address) ++ours_to_eyes;
  };
  // Finding 4: eyes version at 30 deg/s from elsewhere, every 10 ms for 0.5 s.
  const std::int64_t start_ns = rig.sim.time_ns();
  int frames = 0;
  while (rig.sim.time_ns() - start_ns < 500'000'000) {
    rig.sim.transport().send_from_other_host(
        icub_can::velocity_move(rig.s.robot.joint(Joint::eyes_version).can, 30.0, 1e6), rig.sim.time_ns());
    ++frames;
    const auto& r = rig.sim.step(rig.faulty);
    ASSERT_EQ(r.safe, loop::SafeReason::foreign_commands) << "within one period";
    for (const float v : r.cmd_deg_s) ASSERT_EQ(v, 0.0f);
  }
  EXPECT_EQ(ours_to_eyes, 0);  // we leave the commanded group alone
  const auto& io = rig.controller().counters().io;
  EXPECT_EQ(io.foreign_command_frames, static_cast<unsigned>(frames));
  EXPECT_EQ(io.foreign_command_episodes, 1U);
  // Quiet: still safe until foreign_command_quiet_ns has passed, then stabilizing again.
  const std::int64_t quiet_ns = rig.s.controller.foreign_command_quiet_ns;
  const std::int64_t last_ns = rig.sim.time_ns() - rig.period_ns();
  while (rig.sim.time_ns() < last_ns + quiet_ns - rig.period_ns()) {
    ASSERT_EQ(rig.sim.step(rig.faulty).safe, loop::SafeReason::foreign_commands) << rig.sim.time_s();
  }
  for (int i = 0; i < 3 && !rig.streaming(); ++i) rig.sim.step(rig.faulty);
  EXPECT_TRUE(rig.streaming()) << loop::to_string(rig.controller().report().safe);
  EXPECT_GT(ours_to_eyes, 0);
  EXPECT_EQ(io.foreign_command_episodes, 1U);
}

TEST(HeadIo, SendFailuresAreCountedByKind) {
  Rig rig;
  // The first three setup frames find the TX queue full, then two VELOCITY_MOVE frames fail.
  int full = 0;
  int errors = 0;
  rig.faulty.send_result = [&](const hal::CanFrame& f) {
    if (command_of(f) != kVelocityMove && full < 3) return ++full, hal::IoResult::nothing;
    if (command_of(f) == kVelocityMove && rig.sim.time_s() > 0.5 && errors < 2) return ++errors, hal::IoResult::error;
    return hal::IoResult::ok;
  };
  while (rig.sim.time_s() < 1.0) rig.sim.step(rig.faulty);
  const auto& io = rig.controller().counters().io;
  EXPECT_EQ(io.can_tx_full, 3U);
  EXPECT_EQ(io.can_tx_errors, 2U);
  EXPECT_EQ(io.board_retries, 0U);  // a refused setup frame waits for the next slot, no retry
  EXPECT_TRUE(rig.streaming());
}

TEST(HeadIo, FramesAreStampedWithTheirOwnReceiveTime) {
  Rig rig;
  rig.sim.run_until(0.5);
  const auto& head = rig.controller().io().state();
  // POSITION broadcasts come every 5 ms (board 1..3) and 4 ms (torso): each joint's stamp is
  // its last broadcast's board cycle, at or before the read and not older than one period.
  for (int j = 0; j < kNumJoints; ++j) {
    const auto stamp = head.joints.q_stamp_ns[static_cast<std::size_t>(j)];
    EXPECT_LE(stamp, head.t_ns) << j;
    EXPECT_GE(stamp, head.t_ns - 5'000'000) << j;
  }
  EXPECT_EQ(rig.controller().counters().io.can_rx_unstamped, 0U);
}

}  // namespace
}  // namespace gazestab::test
