// Fault injection on vcan (issue 12, Deliver 7): the daemon against gazestab-boards and
// gazestab-mtx, this process the torso host, while the bus, the boards, the IMU and the
// process signals misbehave. Each test asserts: no crash (exit 0 and the "stopped" summary at
// the end), every VELOCITY_MOVE zero within one period (plus the guest's margin) wherever the
// fault makes stabilization unsafe, no VELOCITY_MOVE beyond the joint's configured limit and no
// POSITION broadcast beyond the joint's limits, stabilizing again when the fault clears, the
// fault logged once and counted in the final counters. Label faults; run:
//   tools/vcan.sh ctest --test-dir <build> -L '^faults$' --output-on-failure
#include <gtest/gtest.h>

#include <linux/can/error.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app/daemon_fixture.hpp"
#include "injectors.hpp"

namespace gazestab {
namespace {

using namespace test;
using faults::describe;
using faults::first_nonzero_from;
using faults::stats;

constexpr double kPeriodS = 0.01;          // rate_hz 100
constexpr double kNeckLimitDegS = 50.0;    // config/gazestab.toml: neck_max_velocity_deg_s
constexpr double kEyeLimitDegS = 100.0;    //                       eye_max_velocity_deg_s
constexpr double kTorsoDegS = 10.0;
// One period, plus what the guest adds: a process starved for up to ~100 ms (UML).
const double kSafeWithinS = kPeriodS + 0.15 * vcan_slowdown();
// A starved guest's board emulator skips ticks for 100s of ms: a longer encoder timeout than the
// vcan tests' keeps "stale encoders" to the faults that silence the boards.
const int kEncoderTimeoutMs = vcan_ms(400);
const std::string kZeroLine = "gazestab: every velocity reference zero: ";
const std::string kStabilizing = "gazestab: stabilizing (kff)";

/// The torso yaws +-kTorsoDegS, reversing every second: the neck stays clear of its limits.
std::optional<double> sway(double t) { return std::fmod(t, 2.0) < 1.0 ? kTorsoDegS : -kTorsoDegS; }

class DaemonFaults : public DaemonFixture {
 protected:
  DaemonFaults() : DaemonFixture(faults::kCommandsAndHeadPositions) {}

  /// Boards (with `board_args`), an MTx at rest, the daemon in kFF with `extra`, stabilizing,
  /// torso yaw in velocity mode.
  void start_kff(const std::vector<Override>& extra = {}, const std::vector<std::string>& board_args = {}) {
    ASSERT_NO_FATAL_FAILURE(start_boards(board_args));
    ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0"}));
    ASSERT_NO_FATAL_FAILURE(start_kff_daemon(extra));
  }

  /// The daemon in fused with the kFF fall-back on the boards and IMU already there, stabilizing,
  /// torso yaw in velocity mode.
  void start_fused_daemon() {
    ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"fused\""},
                                            {"estimation", "imu_fallback", "\"kff\""},
                                            {"estimation", "bias_samples", "100"},
                                            {"can", "encoder_timeout_ms", std::to_string(kEncoderTimeoutMs)}}));
    ASSERT_NO_FATAL_FAILURE(start_daemon(120.0));
    ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (fused)", 30000));
    ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());
  }

  /// The daemon in kFF with `extra` on the boards and IMU port already there, stabilizing,
  /// torso yaw in velocity mode.
  void start_kff_daemon(const std::vector<Override>& extra = {}) {
    std::vector<Override> settings{{"estimation", "source", "\"kff\""},
                                   {"can", "encoder_timeout_ms", std::to_string(kEncoderTimeoutMs)},
                                   {"estimation", "model_adaptation", "false"},
                                   {"estimation", "model_latency_adaptation", "false"}};
    settings.insert(settings.end(), extra.begin(), extra.end());
    ASSERT_NO_FATAL_FAILURE(write_settings(settings));
    ASSERT_NO_FATAL_FAILURE(start_daemon(120.0));
    ASSERT_NO_FATAL_FAILURE(wait_for_output(kStabilizing, 30000));
    ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());
  }

  Span sway_for(double seconds, const std::function<bool()>& done = {}) {
    return faults::host_loop(bus_, robot().joint(Joint::torso_yaw).can, sway, seconds, done);
  }

  /// Sways until the neck is commanded again (at most 10 s, scaled for the path); whether it was.
  bool sway_until_stabilizing() {
    std::size_t from = bus_.log().size();
    bool moving = false;
    sway_for(10.0 * vcan_slowdown(), [&] {
      const auto cmds = head_commands(from);
      from = bus_.log().size();
      moving = std::any_of(cmds.begin(), cmds.end(),
                           [](const HeadCmd& c) { return c.velocity && c.joint == kNeckYaw && std::fabs(c.deg_s) > 1.0; });
      return moving;
    });
    return moving;
  }

  /// The daemon stabilizes: a non-zero command to the neck while the torso swayed (from 0.3 s on).
  void expect_stabilizing(const Span& s, const char* when) {
    const auto st = stats(head_commands(), s.begin + 0.3, s.end);
    EXPECT_GT(st[kNeckYaw].largest(), 1.0) << when << ": the neck does not follow the torso (not stabilizing)\n"
                                           << describe(st, s.end - s.begin - 0.3);
  }

  /// Every VELOCITY_MOVE received in [a, b] is zero, and there are some.
  void expect_zero_between(double a, double b, const char* what) {
    const auto st = stats(head_commands(), a, b);
    for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
      EXPECT_GT(st[j].n, 0) << what << ": " << name(faults::head_joint_at(j)) << " gets no (zero) commands";
      EXPECT_EQ(st[j].largest(), 0.0) << what << ": " << name(faults::head_joint_at(j)) << " commanded in the safe state";
    }
  }

  /// The commands turned zero within `detection_s` (the fault's own timeout) + kSafeWithinS of
  /// `t_fault`: non-zero commands may precede, none follows until `t_clear`. Prints the time
  /// from the fault to the last non-zero command; returns it.
  double expect_safe_from(double t_fault, double t_clear, const char* what, double detection_s = 0.0) {
    double last_nonzero = t_fault;
    for (const auto& c : head_commands()) {
      if (c.velocity && c.t >= t_fault && c.t < t_clear && c.deg_s != 0.0) last_nonzero = c.t;
    }
    const double to_safe = last_nonzero - t_fault;
    const double limit = detection_s + kSafeWithinS;
    std::printf("[ safe    ] %s: last non-zero command %.1f ms after the fault (limit %.1f ms)\n", what,
                to_safe * 1e3, limit * 1e3);
    EXPECT_LT(to_safe, limit) << what << ": commands still non-zero after the fault";
    expect_zero_between(last_nonzero + 1e-6, t_clear, what);
    return to_safe;
  }

  /// First non-zero command after `t_clear`, printed and returned (seconds after it).
  std::optional<double> recovery_after(double t_clear, const char* what) {
    const auto t = first_nonzero_from(head_commands(), t_clear);
    if (t) std::printf("[ recover ] %s: stabilizing again %.1f ms after the fault cleared\n", what, (*t - t_clear) * 1e3);
    return t ? std::optional<double>(*t - t_clear) : std::nullopt;
  }

  /// No VELOCITY_MOVE beyond the joint's configured limit (+ one CAN unit), no POSITION beyond
  /// the joint's limits (+ 0.5 deg), over the whole run.
  void expect_within_limits() {
    for (const auto& c : head_commands()) {
      if (!c.velocity) continue;
      const double limit = c.joint < 3 ? kNeckLimitDegS : kEyeLimitDegS;
      const auto& can = joint_map().can(faults::head_joint_at(c.joint));
      const double unit = std::fabs(icub_can::velocity_from_can(1.0, can));  // negative on an inverted joint
      ASSERT_LE(std::fabs(c.deg_s), limit + unit) << name(faults::head_joint_at(c.joint)) << " commanded beyond its limit";
    }
    for (const auto& r : bus_.log()) {
      const auto p = icub_can::decode_position(r.f);
      if (!p || p->address < 1 || p->address > 3) continue;
      for (std::uint8_t axis = 0; axis < 2; ++axis) {
        const auto joint = joint_map().joint_at({p->address, axis});
        if (!joint) continue;
        const auto& spec = robot().joint(*joint);
        const double deg = icub_can::ticks_to_deg(p->ticks[axis], spec.can);
        ASSERT_GE(deg, spec.min_deg - 0.5) << name(*joint) << " beyond its limit";
        ASSERT_LE(deg, spec.max_deg + 0.5) << name(*joint) << " beyond its limit";
      }
    }
  }

  /// SIGTERM: exit 0, the safe stop; the limits held all along.
  void stop_and_check() {
    ASSERT_EQ(daemon_->stop(), 0) << "gazestab did not exit cleanly on SIGTERM";
    check_safe_stop();
    expect_within_limits();
  }

  /// Lines with `words` the daemon printed after it first stabilized.
  int lines(const std::string& words) const {
    const std::string out = daemon_output();
    const auto start = out.find(kStabilizing);
    return start == std::string::npos ? 0 : count_lines(out.substr(start), words);
  }
};

// ---- the bus -------------------------------------------------------------------------------------

TEST_F(DaemonFaults, BusOffZeroesEveryCommandUntilRestarted) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the fault";
  const double t_fault = faults::monotonic_s();
  ASSERT_TRUE(faults::send_bus_error(bus_, faults::BusError::bus_off));
  sway_for(1.5);
  const double t_clear = faults::monotonic_s();
  ASSERT_TRUE(faults::send_bus_error(bus_, faults::BusError::restarted));
  const Span after = sway_for(1.5);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());

  expect_safe_from(t_fault, t_clear, "bus-off");
  const auto recovered = recovery_after(t_clear, "restarted");
  ASSERT_TRUE(recovered) << "no command after the restart";
  EXPECT_LT(*recovered, 0.5 * vcan_slowdown());
  expect_stabilizing(after, "after the restart");
  EXPECT_EQ(lines(kZeroLine + "CAN bus-off"), 1);
  EXPECT_EQ(final_counter(daemon_output(), "CAN error frames"), 2);
}

TEST_F(DaemonFaults, ErrorPassiveAndErrorFramesAreCountedWhileStabilizing) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the fault";
  // Error-passive: the controller still sends and receives; a warning, not a reason to stop.
  ASSERT_TRUE(faults::send_bus_error(bus_, faults::BusError::error_passive));
  const Span passive = sway_for(1.0);
  ASSERT_TRUE(faults::send_bus_error(bus_, faults::BusError::error_active));
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(bus_.send_error_frame(CAN_ERR_PROT, 0));  // bus errors
  const Span after = sway_for(1.0);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  expect_stabilizing(passive, "error-passive");
  expect_stabilizing(after, "after 50 protocol error frames");
  EXPECT_EQ(lines(kZeroLine + "CAN bus-off"), 0) << "an error-passive bus is not unsafe";
  EXPECT_EQ(final_counter(daemon_output(), "CAN error frames"), 52);
}

TEST_F(DaemonFaults, RandomBurstIsSurvivedWithoutALogFlood) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the fault";
  const double t_burst = faults::monotonic_s();
  // 20,000 frames back to back on the host's vcan; a starved guest takes ~1 ms a frame.
  const int burst = static_cast<int>(20000 / (vcan_slowdown() * vcan_slowdown()));
  const int sent = faults::random_burst(bus_, 12, burst);
  const double t_done = faults::monotonic_s();
  std::printf("[ burst   ] %d random frames (seed 12) in %.2f s\n", sent, t_done - t_burst);
  EXPECT_EQ(sent, burst);
  // Random frames reach the emulated boards too (modes, shifts, limits): the daemon may stop
  // and re-enable; it must come back within a few seconds.
  sway_until_stabilizing();
  const Span settled = sway_for(1.0);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  expect_stabilizing(settled, "after the burst");
  const auto recovered = recovery_after(t_done, "after the burst");
  EXPECT_TRUE(recovered);
  std::printf("[ burst   ] log lines: %d safe-state lines, %d stabilizing lines\n", lines(kZeroLine),
              lines(kStabilizing));
  EXPECT_LE(lines(kZeroLine), 10) << "a log flood";
}

// ---- the boards ----------------------------------------------------------------------------------

/// Polling frames with command `cmd` from us (source 0) to each head joint received after `from`.
std::array<int, kNumHeadJoints> setup_frames(const faults::BusView& bus, icub_can::Cmd cmd, double from) {
  std::array<int, kNumHeadJoints> n{};
  for (const auto& r : bus.log()) {
    const auto p = icub_can::decode_polling(r.f);
    if (r.t < from || !p || p->source != 0 || !p->is(cmd)) continue;
    const auto joint = joint_map().joint_at(p->target());
    if (joint && index(*joint) >= kNumTorsoJoints) ++n[static_cast<std::size_t>(index(*joint) - kNumTorsoJoints)];
  }
  return n;
}

/// Neck yaw's velocity as its POSITION broadcasts show it, deg/s, over [a, b].
double neck_yaw_encoder_velocity(const faults::BusView& bus, double a, double b) {
  const auto at = joint_map().address_of(Joint::neck_yaw);
  const auto& can = joint_map().can(Joint::neck_yaw);
  std::optional<Rx> first, last;
  std::optional<icub_can::PositionBroadcast> p0, p1;
  for (const auto& r : bus.log()) {
    const auto p = icub_can::decode_position(r.f);
    if (!p || p->address != at.address || r.t < a || r.t > b) continue;
    if (!p0) p0 = p, first = r;
    p1 = p, last = r;
  }
  if (!p0 || last->t - first->t < 0.1) return 0.0;
  return (icub_can::ticks_to_deg(p1->ticks[at.axis], can) - icub_can::ticks_to_deg(p0->ticks[at.axis], can)) /
         (last->t - first->t);
}

class BoardsRestart : public DaemonFaults, public ::testing::WithParamInterface<bool> {};

// Finding 2 (and 1 with --firmware-defaults): boards killed, the daemon stops commanding (stale
// encoders); boards back, the daemon re-enables them by itself, with its shift and watchdog.
TEST_P(BoardsRestart, KilledBoardsStopTheHeadAndAreReEnabledWhenBack) {
  const bool firmware_defaults = GetParam();
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the fault";
  const double t_kill = faults::monotonic_s();
  ASSERT_EQ(boards_->stop(), 0);
  sway_for(1.5);
  double t_last_broadcast = t_kill;
  for (const auto& r : bus_.log()) {
    if (icub_can::decode_position(r.f)) t_last_broadcast = std::max(t_last_broadcast, r.t);
  }
  const double t_restart = faults::monotonic_s();
  ASSERT_NO_FATAL_FAILURE(start_boards(firmware_defaults ? std::vector<std::string>{"--firmware-defaults"}
                                                         : std::vector<std::string>{}));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());  // the torso board restarted too
  sway_until_stabilizing();
  const Span after = host(kTorsoDegS, 1.5);  // one way: the neck's velocity has a mean to compare
  ASSERT_NO_FATAL_FAILURE(stop_and_check());

  // From the last POSITION broadcast: the encoder timeout, then one period.
  expect_safe_from(t_last_broadcast, t_restart, "boards killed (from the last broadcast)", kEncoderTimeoutMs * 1e-3);
  const auto recovered = recovery_after(t_restart, "boards restarted");
  ASSERT_TRUE(recovered) << "the daemon never re-enabled the restarted boards (finding 2)";
  expect_stabilizing(after, "after the restart");
  // Once; a starved guest's emulator also falls silent for longer than the timeout now and then.
  EXPECT_GE(lines(kZeroLine + "stale encoders"), 1);
  EXPECT_LE(lines(kZeroLine + "stale encoders"), 3) << "a log flood";
  // Every re-enable sends the shift and the watchdog (a board back with its power-on defaults
  // would otherwise run 16x too fast and without the 100 ms watchdog): counted from the boards'
  // first broadcast after the restart (what went out while they were dead reached nobody).
  double t_up = faults::monotonic_s();
  for (const auto& r : bus_.log()) {
    if (r.t > t_restart && icub_can::decode_position(r.f)) {
      t_up = r.t;
      break;
    }
  }
  const auto shifts = setup_frames(bus_, icub_can::Cmd::SET_VEL_SHIFT, t_up);
  const auto timeouts = setup_frames(bus_, icub_can::Cmd::SET_VEL_TIMEOUT, t_up);
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GE(shifts[j], 1) << name(faults::head_joint_at(j)) << ": no SET_VEL_SHIFT after the restart";
    EXPECT_GE(timeouts[j], 1) << name(faults::head_joint_at(j)) << ": no SET_VEL_TIMEOUT after the restart";
  }
  // What the encoders show matches what was commanded (not 16x).
  const auto st = stats(head_commands(), after.begin + 0.3, after.end);
  const double commanded = st[kNeckYaw].mean;
  const double seen = neck_yaw_encoder_velocity(bus_, after.begin + 0.3, after.end);
  std::printf("[ scale   ] neck yaw after the restart: commanded mean %.2f deg/s, encoders %.2f deg/s\n", commanded, seen);
  EXPECT_NEAR(seen, commanded, 0.3 * std::fabs(commanded) + 0.5) << "the restarted board's velocity scale";
  const auto board_retries = final_counter(daemon_output(), "enable retries");
  ASSERT_TRUE(board_retries);
  EXPECT_GE(*board_retries, 1) << "the re-enable is not counted";
}

INSTANTIATE_TEST_SUITE_P(Boards, BoardsRestart, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "FirmwareDefaults" : "ConfiguredDefaults"; });

// Finding 1: a board reset in place (power-cycle: silent, then firmware defaults) and put back
// into velocity mode by another process. The daemon must notice (the reset, or the plausibility
// monitor: the encoders run 16x faster than commanded), stop, and re-enable with its own shift
// and watchdog; no joint ever beyond its limit.
TEST_F(DaemonFaults, BoardResetInPlaceAndPutBackToVelocityElsewhereIsReEnabled) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the fault";
  const double t_reset = faults::monotonic_s();
  ASSERT_TRUE(boards_->signal(SIGUSR1)) << "gazestab-boards has no SIGUSR1 reset";
  sway_for(0.6 * vcan_slowdown());
  // Another process (a yarprobotinterface, a script) puts every head joint back to velocity.
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    bus_.send_waiting(icub_can::encode_set_control_mode(joint_map().address_of(faults::head_joint_at(j)),
                                                        icub_can::ControlMode::velocity));
  }
  torso_yaw_to_velocity_mode();
  sway_until_stabilizing();
  const Span after = host(kTorsoDegS, 1.5);  // one way: the neck's velocity has a mean to compare
  ASSERT_NO_FATAL_FAILURE(stop_and_check());  // includes: no encoder ever beyond its limit
  const auto shifts = setup_frames(bus_, icub_can::Cmd::SET_VEL_SHIFT, t_reset);
  const auto timeouts = setup_frames(bus_, icub_can::Cmd::SET_VEL_TIMEOUT, t_reset);
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GE(shifts[j], 1) << name(faults::head_joint_at(j)) << ": no SET_VEL_SHIFT after the reset";
    EXPECT_GE(timeouts[j], 1) << name(faults::head_joint_at(j)) << ": no SET_VEL_TIMEOUT after the reset";
  }
  expect_stabilizing(after, "after the reset");
  const auto st = stats(head_commands(), after.begin + 0.3, after.end);
  const double seen = neck_yaw_encoder_velocity(bus_, after.begin + 0.3, after.end);
  std::printf("[ scale   ] neck yaw after the reset: commanded mean %.2f deg/s, encoders %.2f deg/s\n",
              st[kNeckYaw].mean, seen);
  EXPECT_NEAR(seen, st[kNeckYaw].mean, 0.3 * std::fabs(st[kNeckYaw].mean) + 0.5);
  EXPECT_GE(lines(kZeroLine), 1) << "the reset was not noticed";
  EXPECT_LE(lines(kZeroLine), 2) << "a log flood";
}

// Finding 4: another host sends VELOCITY_MOVE to eyes version (cangen -g 10 -I 003 -L 5 -D
// 1C1111FF7F -n 300): the daemon stops commanding the eyes ("another host commands the ...")
// until the other host has been quiet for a while, then commands them again.
TEST_F(DaemonFaults, AnotherHostCommandingTheEyesStopsUsUntilItIsQuiet) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the fault";
  const double t_fault = faults::monotonic_s();
  const auto& version = joint_map().can(Joint::eyes_version);
  faults::foreign_velocity(bus_, version, 0, 30.0, 150, 10);
  const double t_clear = faults::monotonic_s();
  sway_for(10.0 * vcan_slowdown(), [&] { return output_has("foreign commands stopped"); });
  const Span after = sway_for(1.5);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  // The eyes: no non-zero VELOCITY_MOVE from one period (+ margin) after the first foreign frame
  // until the other host stopped (zero, or none at all: the group left alone).
  double last_nonzero = t_fault;
  for (const auto& c : head_commands()) {
    if (c.velocity && c.joint >= 3 && c.t >= t_fault && c.t < t_clear && c.deg_s != 0.0) last_nonzero = c.t;
  }
  std::printf("[ safe    ] another host on eyes version: last non-zero eye command %.1f ms after its first frame\n",
              (last_nonzero - t_fault) * 1e3);
  EXPECT_LT(last_nonzero - t_fault, kSafeWithinS) << "we kept commanding the eyes another host commands";
  double t_back = 0.0;
  for (const auto& c : head_commands()) {
    if (c.velocity && c.joint >= 3 && c.t >= t_clear && c.deg_s != 0.0 && t_back == 0.0) t_back = c.t;
  }
  EXPECT_GT(t_back, 0.0) << "the eyes are never commanded again after the other host went quiet";
  if (t_back > 0.0) std::printf("[ recover ] eyes commanded again %.1f ms after the other host's last frame\n", (t_back - t_clear) * 1e3);
  expect_stabilizing(after, "after the other host went quiet");
  EXPECT_EQ(lines("gazestab: another host commands the"), 1) << "logged once";
}

// ---- the encoders and the IMU ----------------------------------------------------------------------

// Finding 3: random POSITION broadcasts of the eyes' board (cangen vcan0 -g 2 -I 131 -L 8 -D r
// -n 500) must not be believed: with the torso still there is nothing to command, and nothing
// may be commanded from garbage.
TEST_F(DaemonFaults, GarbageEncoderBroadcastsAreNotBelieved) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  host(std::nullopt, 0.5);
  const double t_fault = faults::monotonic_s();
  EXPECT_EQ(faults::garbage_frames(bus_, 3, 0x131, 500, 2), 500);
  const double t_clear = faults::monotonic_s();
  host(std::nullopt, 0.5);
  sway_until_stabilizing();
  const Span after = sway_for(1.5);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  const auto during = stats(head_commands(), t_fault, t_clear + 0.5);
  std::printf("[ garbage ] commands while the garbage came (torso still):\n%s", describe(during, t_clear - t_fault).c_str());
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_LT(during[j].largest(), 0.5) << name(faults::head_joint_at(j)) << " commanded from garbage encoders";
  }
  expect_stabilizing(after, "after the garbage");
  // Random 32-bit positions are all far outside the limits: (nearly) every one rejected, and the
  // eyes named once each, not believed and not a flood.
  const std::string out = daemon_output();
  const long rejected = final_counter(out, "rejected outside the limits").value_or(0);
  std::printf("[ garbage ] positions rejected outside the limits: %ld of 1000 sent\n", rejected);
  EXPECT_GE(rejected, 900) << "garbage positions were believed";
  EXPECT_GE(lines(kZeroLine + "encoder positions implausible"), 1);
  EXPECT_GE(count_lines(out, "positions implausible (outside the limits or jumping), rejected"), 1);
  EXPECT_LE(lines(kZeroLine), 1) << "a log flood";
}

// Finding 5: kFF needs no IMU: a missing port must not stop the daemon.
TEST_F(DaemonFaults, KffRunsWithoutAnImuPort) {
  ASSERT_NO_FATAL_FAILURE(start_boards());
  pty_ = (dir_ / "no-such-imu").string();
  ASSERT_NO_FATAL_FAILURE(start_kff_daemon());
  const Span moving = sway_for(1.5);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  expect_stabilizing(moving, "kFF without an IMU");
  EXPECT_EQ(lines(kZeroLine + "IMU"), 0) << "kFF stopped for the IMU it does not need";
}

// iFB on a gyro that turns non-finite, then absurd (far beyond the MTx's 1200 deg/s), then sane
// again: zero commands within a period of each bad sample, stabilizing when it is sane.
TEST_F(DaemonFaults, NanAndAbsurdGyroZeroTheCommandsUntilSaneAgain) {
  ASSERT_NO_FATAL_FAILURE(start_boards());
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro-file", "-"}, /*stdin_pipe=*/true));
  ASSERT_TRUE(mtx_->write_stdin("0 0 0 0\n"));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"ifb\""},
                                          {"can", "encoder_timeout_ms", std::to_string(kEncoderTimeoutMs)},
                                          {"estimation", "imu_fallback", "\"zero\""},
                                          {"estimation", "bias_samples", "100"}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(120.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (ifb)", 30000));
  const auto turning = [&](const char* when) {
    ASSERT_TRUE(mtx_->write_stdin("0 2.865 2.865 2.865\n"));  // deg/s: 0.05 rad/s
    const Span s = host(std::nullopt, 1.0);
    const auto st = stats(head_commands(), s.begin + 0.4, s.end);
    EXPECT_GT(st[kNeckYaw].largest(), 0.5) << when << ": iFB does not counter a turning head\n" << describe(st, 0.6);
  };
  turning("before");
  for (const char* bad : {"0 nan nan nan\n", "0 57296 -57296 57296\n"}) {  // deg/s: 1000 rad/s
    const double t_fault = faults::monotonic_s();
    ASSERT_TRUE(mtx_->write_stdin(bad));
    host(std::nullopt, 1.0);
    const double t_clear = faults::monotonic_s();
    expect_safe_from(t_fault, t_clear, bad[2] == 'n' ? "NaN gyro" : "absurd gyro");
    turning("after a bad gyro");
  }
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  EXPECT_LE(lines(kZeroLine), 2) << "a log flood";
}

// Finding 5 / Deliver 3: the MTx unplugged (its pty closed, the link removed) and plugged back
// (a new pty behind the same path): fused falls back to kFF and comes back.
TEST_F(DaemonFaults, ImuUnpluggedAndRepluggedRecovers) {
  ASSERT_NO_FATAL_FAILURE(start_boards());
  const std::string link = (dir_ / "imu").string();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0", "--link", link}));
  pty_ = link;
  ASSERT_NO_FATAL_FAILURE(start_fused_daemon());
  const std::string fallback = "gazestab: estimation source kff (configured fused): IMU stale";
  const std::string back = "gazestab: estimation source fused (configured fused)";
  ASSERT_NE(mtx_->stop(), -1);
  sway_for(10.0 * vcan_slowdown(), [&] { return output_has(fallback); });
  ASSERT_TRUE(output_has(fallback)) << "no fall-back after the MTx was unplugged";
  const Span on_kff = sway_for(1.0);
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0", "--link", link}));
  sway_for(20.0 * vcan_slowdown(), [&] { return output_has(back); });
  const Span after = sway_for(1.0);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  EXPECT_TRUE(output_has(back)) << "fused never came back after the MTx was plugged in again";
  expect_stabilizing(on_kff, "on the kFF fall-back");
  expect_stabilizing(after, "after the re-plug");
  EXPECT_EQ(count_lines(daemon_output(), fallback), 1) << "logged once";
}

// Deliver 3: the MTx at another baud rate than the port: only checksum failures arrive; the
// log names the baud rate once, and kFF (the fall-back) keeps stabilizing.
TEST_F(DaemonFaults, WrongBaudRateIsNamedInTheLog) {
  ASSERT_NO_FATAL_FAILURE(start_boards());
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0", "--measuring", "--baud-mismatch", "57600:115200"}));
  ASSERT_NO_FATAL_FAILURE(start_kff_daemon());
  const std::string named = "is the baud rate";
  sway_for(20.0 * vcan_slowdown(), [&] { return output_has(named); });
  const Span moving = sway_for(1.0);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  EXPECT_EQ(count_lines(daemon_output(), named), 1) << "the wrong baud rate named once";
  expect_stabilizing(moving, "kFF with a garbled IMU");
}

// Garbage on the pty: one MTData frame in two with a flipped byte (checksum failures between
// good frames): fused keeps running on the good ones, no fall-back, no safe state.
TEST_F(DaemonFaults, CorruptFramesOnThePtyAreSkipped) {
  ASSERT_NO_FATAL_FAILURE(start_boards());
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0", "--corrupt-every", "2"}));
  ASSERT_NO_FATAL_FAILURE(start_fused_daemon());
  ASSERT_TRUE(sway_until_stabilizing());
  const Span moving = sway_for(2.0);
  ASSERT_NO_FATAL_FAILURE(stop_and_check());
  expect_stabilizing(moving, "fused with every other MTData frame corrupt");
  EXPECT_FALSE(output_has("IMU stale")) << "half the frames are good: the IMU is not stale";
}

// ---- process signals -------------------------------------------------------------------------------

class DaemonStopSignal : public DaemonFaults, public ::testing::WithParamInterface<int> {};

TEST_P(DaemonStopSignal, MidMotionEndsWithZeroVelocityThenPositionMode) {
  ASSERT_NO_FATAL_FAILURE(start_kff());
  ASSERT_TRUE(sway_until_stabilizing()) << "not stabilizing before the signal";
  sway_for(0.2);
  const int sig = GetParam();
  ASSERT_TRUE(daemon_->signal(sig));
  EXPECT_EQ(daemon_->wait_exit(vcan_ms(10000)), 0) << strsignal(sig) << ": gazestab did not exit 0";
  check_safe_stop();
  expect_within_limits();
}

INSTANTIATE_TEST_SUITE_P(Signals, DaemonStopSignal, ::testing::Values(SIGTERM, SIGINT, SIGHUP),
                         [](const auto& p) { return std::string(sigabbrev_np(p.param)); });

}  // namespace
}  // namespace gazestab
