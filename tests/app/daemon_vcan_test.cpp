// The daemon end to end: `gazestab run` against gazestab-boards on vcan0 and
// gazestab-mtx on a pty, this process acting as the torso host (VELOCITY_MOVE to torso yaw at
// 100 Hz) and reading the bus (the fixture: daemon_fixture.hpp). Label vcan: run where vcan0 exists,
//   tools/vcan.sh ctest --test-dir <build> -L "^vcan$" -R Daemon --output-on-failure
// Without vcan0 these tests FAIL (the bus socket is asserted), they never skip.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app/daemon_fixture.hpp"
#include "estimation/kff.hpp"
#include "kinematics/head_kinematics.hpp"
#include "stabilization/laws.hpp"

namespace gazestab {
namespace {

using namespace test;
using faults::describe;
using faults::stats;
using faults::zero_from;

class DaemonVcan : public DaemonFixture {};


/// The daemon's kFF command for a torso yaw velocity at the boards' home pose (every joint 0,
/// vergence clamped to the controller's 1 deg), from the library: kFF x_fp_dot = J_TN[:, torso]
/// q_T_dot, then the decoupled law (neck cancels w, eyes cancel v + J_Nv q_N_dot). deg/s.
std::array<double, kNumHeadJoints> expected_kff_command(double torso_yaw_deg_s) {
  kin::JointVector q = kin::JointVector::Zero();
  q(index(Joint::eyes_vergence)) = 1.0 * kDeg;
  kin::HeadKinematicsData data;
  EXPECT_EQ(kin::compute(robot(), q, data), kin::KinStatus::ok);
  est::FixationVelocity x_fp_dot;
  est::kff_velocity(data, Eigen::Vector3d(torso_yaw_deg_s * kDeg, 0.0, 0.0), x_fp_dot);
  Eigen::Vector3d q_N_dot, q_E_dot;
  stab::DlsParams dls;
  dls.sigma_threshold = 0.02;
  dls.lambda_max = 0.02;
  stab::decoupled_law(data, {}, x_fp_dot, dls, q_N_dot, q_E_dot);
  return {q_N_dot(0) / kDeg, q_N_dot(1) / kDeg, q_N_dot(2) / kDeg,
          q_E_dot(0) / kDeg, q_E_dot(1) / kDeg, q_E_dot(2) / kDeg};
}

/// The sign a neck-yaw velocity must have to cancel a positive torso yaw, from the joint axes
/// alone (forward kinematics at the home pose, not the law): torso yaw turns the head about its
/// axis z_T, neck yaw about z_N; cancelling needs q_N_dot z_N = -q_T_dot z_T.
double neck_yaw_sign_for_positive_torso_yaw() {
  kin::JointVector q = kin::JointVector::Zero();
  q(index(Joint::eyes_vergence)) = 1.0 * kDeg;
  kin::HeadKinematicsData data;
  kin::compute(robot(), q, data);
  // Chain order: torso pitch, roll, yaw, neck pitch, roll, yaw; link k turns about z of oMi[k-1].
  const Eigen::Vector3d z_T = data.oMi[2].block<3, 1>(0, 2);
  const Eigen::Vector3d z_N = data.oMi[5].block<3, 1>(0, 2);
  std::printf("[ axes   ] home pose, root frame: torso yaw axis (%.3f %.3f %.3f), neck yaw axis (%.3f %.3f %.3f)\n",
              z_T(0), z_T(1), z_T(2), z_N(0), z_N(1), z_N(2));
  EXPECT_GT(std::fabs(z_T.dot(z_N)), 0.99) << "torso yaw and neck yaw axes not parallel at home";
  return z_T.dot(z_N) > 0 ? -1.0 : 1.0;
}

TEST_F(DaemonVcan, KffNeckCancelsTorsoYawAtTheCommandRateAndStopsSafely) {
  start_boards();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0"}));
  // The board mock's joints follow their commands at once, unlike a neck: the adaptation would
  // fit that plant and the eyes would take its modelled translation, not the library's law here.
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"kff\""},
                                          {"estimation", "torso_velocity", "\"commanded\""},
                                          {"estimation", "model_adaptation", "false"},
                                          {"estimation", "model_latency_adaptation", "false"}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(55.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (kff)", 30000));
  EXPECT_TRUE(output_has("gazestab: running"));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());

  const double v_torso = 10.0;
  const Span quiet = host(std::nullopt, 1.0);
  const Span moving = host(v_torso, 3.0);
  const Span after = host(std::nullopt, 1.0);
  const int sigterm_status = daemon_->stop();
  ASSERT_EQ(sigterm_status, 0) << "gazestab did not exit cleanly on SIGTERM";
  bus_.wait_ms(500);  // the last cycles and the safe stop may still sit in this socket

  const auto cmds = head_commands();
  const double window = moving.end - (moving.begin + 0.5);
  const auto still = stats(cmds, quiet.begin + 0.2, quiet.end);
  const auto move = stats(cmds, moving.begin + 0.5, moving.end);
  const auto rest = stats(cmds, after.begin + 0.5, after.end);
  const auto expected = expected_kff_command(v_torso);
  std::printf("[ still  ] before the torso moves:\n%s", describe(still, quiet.end - quiet.begin - 0.2).c_str());
  std::printf("[ moving ] torso yaw %+.1f deg/s, from 0.5 s after the first torso command:\n%s", v_torso,
              describe(move, window).c_str());
  std::printf("[ expect ] library kFF + decoupled law at the home pose: neck (%.3f %.3f %.3f) eyes (%.3f %.3f %.3f)\n",
              expected[0], expected[1], expected[2], expected[3], expected[4], expected[5]);
  std::printf("[ rest   ] torso commands stopped (0.5 s on):\n%s", describe(rest, after.end - after.begin - 0.5).c_str());
  std::printf("[ bus    ] %zu frames received, %llu dropped by the socket\n", bus_.log().size(),
              static_cast<unsigned long long>(bus_.rx_dropped()));

  // Rate: one VELOCITY_MOVE per joint per cycle at 100 Hz, missed periods skipped (a loaded
  // guest runs far fewer): never above 100 /s, and exactly one per cycle the daemon counted
  // (+1: the zero of the safe stop) when this socket lost nothing.
  const auto cycles = final_cycles(daemon_output());
  ASSERT_TRUE(cycles) << "no \"cycles N, overruns (missed periods) M\" in the daemon's output";
  const auto all = stats(cmds, 0.0, 1e300);
  std::printf("[ rate   ] daemon: %ld cycles, %ld missed periods (%.0f %% of the periods ran)\n", (*cycles)[0],
              (*cycles)[1], 100.0 * static_cast<double>((*cycles)[0]) / static_cast<double>((*cycles)[0] + (*cycles)[1]));
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    const double rate = move[j].n / window;
    EXPECT_LT(rate, 105.0) << name(faults::head_joint_at(j));
    EXPECT_GT(rate, 15.0 / vcan_slowdown()) << name(faults::head_joint_at(j)) << ": the guest is too loaded, or the daemon stalls";
    if (bus_.rx_dropped() == 0) {
      EXPECT_EQ(all[j].n, (*cycles)[0] + 1) << name(faults::head_joint_at(j)) << ": VELOCITY_MOVE frames vs daemon cycles";
    }
  }
  // Sign: a torso yaw turns the head about the vertical; the neck turns it back. In joint units
  // the sign follows from the axes (antiparallel on the iCub: the same sign as the torso).
  const double sign = neck_yaw_sign_for_positive_torso_yaw();
  std::printf("[ sign   ] neck yaw must be %s for a positive torso yaw\n", sign > 0 ? "positive" : "negative");
  EXPECT_GT(expected[kNeckYaw] * sign, 0.9 * v_torso) << "the library's law disagrees with the axes";
  EXPECT_GT(move[kNeckYaw].mean * sign, 0.0) << "neck yaw does not oppose the torso yaw";
  EXPECT_NEAR(move[kNeckYaw].mean, expected[kNeckYaw], 0.25 * v_torso) << "neck yaw magnitude (some cycles safe?)";
  const double weakest = sign > 0 ? move[kNeckYaw].min : -move[kNeckYaw].max;   // along `sign`
  const double strongest = sign > 0 ? move[kNeckYaw].max : -move[kNeckYaw].min;
  EXPECT_GE(weakest, 0.0) << "neck yaw with the wrong sign during the torso yaw";
  EXPECT_NEAR(strongest, std::fabs(expected[kNeckYaw]), 0.1) << "largest neck yaw command";
  for (std::size_t j : {std::size_t{0}, std::size_t{1}}) {
    EXPECT_NEAR(move[j].mean, expected[j], 0.1 * v_torso) << name(faults::head_joint_at(j));
  }
  for (std::size_t j = 3; j < kNumHeadJoints; ++j) {
    EXPECT_NEAR(move[j].mean, expected[j], 0.5 + 0.3 * std::fabs(expected[j])) << name(faults::head_joint_at(j));
    if (std::fabs(expected[j]) > 1.0) {
      EXPECT_GT(move[j].mean * expected[j], 0.0) << name(faults::head_joint_at(j)) << " sign";
    }
  }
  // No torso motion, no command (the position hold is off).
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(still[j].n, 0) << name(faults::head_joint_at(j));
    EXPECT_NEAR(still[j].mean, 0.0, 0.3) << name(faults::head_joint_at(j)) << " before the torso moved";
    EXPECT_GT(rest[j].n, 0) << name(faults::head_joint_at(j));
    EXPECT_NEAR(rest[j].mean, 0.0, 0.3) << name(faults::head_joint_at(j)) << " after the torso stopped";
  }
  check_safe_stop();
}

TEST_F(DaemonVcan, SilentBoardsZeroTheCommands) {
  start_boards();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0"}));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"kff\""}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(55.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (kff)", 30000));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());

  const Span moving = host(10.0, 1.5);
  const auto before = stats(head_commands(), moving.begin + 0.5, moving.end);
  std::printf("[ moving ] before the boards go silent:\n%s", describe(before, moving.end - moving.begin - 0.5).c_str());
  ASSERT_GT(before[kNeckYaw].mean * neck_yaw_sign_for_positive_torso_yaw(), 5.0)
      << "the neck does not compensate: nothing to see stop";

  const double t_kill = monotonic_s();
  ASSERT_EQ(boards_->stop(), 0) << "gazestab-boards did not exit on SIGTERM";
  host(10.0, 1.5);  // the torso host keeps commanding
  ASSERT_NO_FATAL_FAILURE(wait_for_output("every velocity reference zero: stale encoders", 10000));

  double t_last_broadcast = 0.0;
  for (const auto& r : bus_.log()) {
    if (icub_can::decode_position(r.f)) t_last_broadcast = std::max(t_last_broadcast, r.t);
  }
  const auto cmds = head_commands();
  const auto t_zero = zero_from(cmds, t_last_broadcast);
  ASSERT_TRUE(t_zero) << "the head commands are not zero after the boards went silent";
  const auto after = stats(cmds, *t_zero, monotonic_s());
  std::printf("[ silent ] boards SIGTERM at +0, last POSITION broadcast %+.1f ms, commands all zero from %+.1f ms "
              "(%.1f ms = %.1f periods after the last broadcast; encoder timeout %d ms)\n%s",
              (t_last_broadcast - t_kill) * 1e3, (*t_zero - t_kill) * 1e3, (*t_zero - t_last_broadcast) * 1e3,
              (*t_zero - t_last_broadcast) * 100.0, kSensorTimeoutMs, describe(after, monotonic_s() - *t_zero).c_str());
  EXPECT_LT(*t_zero - t_last_broadcast, kLateZeroS)
      << "zero commands came late (encoder timeout " << kSensorTimeoutMs << " ms)";
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(after[j].n, kMinZeroCommands) << name(faults::head_joint_at(j)) << ": the daemon must keep sending (zero) commands";
    EXPECT_EQ(after[j].max, 0.0) << name(faults::head_joint_at(j));
    EXPECT_EQ(after[j].min, 0.0) << name(faults::head_joint_at(j));
  }
  ASSERT_EQ(daemon_->stop(), 0);
  check_safe_stop();
}

TEST_F(DaemonVcan, SilentImuMakesFusedFallBackToKff) {
  start_boards();
  // Silent (no bytes, the pty stays open) 10 s after GoToMeasurement: after calibration.
  const std::string silent_after_s = std::to_string(vcan_ms(10000) / 1000);
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0", "--stop-after", silent_after_s}));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"fused\""},
                                          {"estimation", "imu_fallback", "\"kff\""},
                                          {"estimation", "bias_samples", "100"}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(55.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (fused)", 30000));
  EXPECT_TRUE(output_has("gazestab: calibrating gyro bias"));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());

  // Torso yaw for 1.5 s with the IMU alive, then still until the MTx falls silent (the neck
  // must stay clear of its limit: 10 deg/s for long drives it into the 5 deg margin), then again.
  const std::string fallback = "gazestab: estimation source kff (configured fused): IMU stale";
  const Span fused = host(10.0, 1.5);
  host(std::nullopt, 25.0 * vcan_slowdown(), [&] { return output_has(fallback); });
  ASSERT_TRUE(output_has(fallback)) << "no fall-back line after the MTx went silent";
  const Span kff = host(10.0, 2.0);
  ASSERT_EQ(daemon_->stop(), 0);
  bus_.wait_ms(500);

  const auto cmds = head_commands();
  const auto before = stats(cmds, fused.begin + 0.5, fused.end);
  const auto after = stats(cmds, kff.begin + 0.3, kff.end);
  const auto expected = expected_kff_command(10.0);
  std::printf("[ fused  ] torso yaw +10 deg/s, gyro 0 (a head held still, as far as the MTx says):\n%s",
              describe(before, fused.end - fused.begin - 0.5).c_str());
  std::printf("[ kff    ] after the fall-back (expected neck yaw %.3f):\n%s", expected[kNeckYaw],
              describe(after, kff.end - kff.begin - 0.3).c_str());
  EXPECT_NEAR(after[kNeckYaw].mean, expected[kNeckYaw], 1.5) << "kFF after the fall-back: neck yaw opposes the torso";
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(after[j].n / (kff.end - kff.begin - 0.3), 15.0 / vcan_slowdown());
  }
  check_safe_stop();
}

TEST_F(DaemonVcan, UnpluggedImuWithZeroFallbackZeroesIfbCommands) {
  start_boards();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro-file", "-"}, /*stdin_pipe=*/true));
  ASSERT_TRUE(mtx_->write_stdin("0 0 0 0\n"));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"ifb\""},
                                          {"estimation", "imu_fallback", "\"zero\""},
                                          {"estimation", "bias_samples", "100"}}));
  const double duration = 20.0;
  const double t_start = monotonic_s();
  ASSERT_NO_FATAL_FAILURE(start_daemon(duration));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (ifb)", 30000));

  // The MTx now reports a head rotation (0.05 rad/s = 2.865 deg/s about each sensor axis): iFB
  // counters it.
  ASSERT_TRUE(mtx_->write_stdin("0 2.865 2.865 2.865\n"));
  const Span turning = host(std::nullopt, 0.8);
  const auto cmds_turning = head_commands();
  const auto during = stats(cmds_turning, turning.begin + 0.3, turning.end);
  std::printf("[ ifb    ] gyro 0.05 rad/s per axis:\n%s", describe(during, turning.end - turning.begin - 0.3).c_str());
  double largest = 0.0;
  for (const auto& s : during) largest = std::max({largest, std::fabs(s.min), std::fabs(s.max)});
  ASSERT_GT(largest, 0.5) << "iFB does not command anything for a turning head";

  const double t_kill = monotonic_s();
  ASSERT_NE(mtx_->stop(), -1);  // the pty master closes: reads fail, the daemon retries once a second
  const std::string stale = "gazestab: estimation source none (configured ifb): IMU stale";
  host(std::nullopt, 10.0 * vcan_slowdown(), [&] { return output_has(stale); });
  EXPECT_TRUE(output_has(stale)) << "no zero fall-back line after the MTx went away";
  host(std::nullopt, 1.0);

  const auto cmds = head_commands();
  const auto t_zero = zero_from(cmds, t_kill);
  ASSERT_TRUE(t_zero) << "the head commands are not zero after the IMU went away";
  const auto after = stats(cmds, *t_zero, monotonic_s());
  std::printf("[ silent ] MTx killed at +0, commands all zero from %+.1f ms (IMU timeout %d ms)\n%s",
              (*t_zero - t_kill) * 1e3, kSensorTimeoutMs, describe(after, monotonic_s() - *t_zero).c_str());
  EXPECT_LT(*t_zero - t_kill, kLateZeroS) << "zero commands came late (IMU timeout " << kSensorTimeoutMs << " ms)";
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(after[j].n, kMinZeroCommands) << name(faults::head_joint_at(j));
    EXPECT_EQ(after[j].max, 0.0) << name(faults::head_joint_at(j));
  }
  // This one ends by --duration, not SIGTERM.
  bus_.wait_ms(45000, [&] { return !daemon_->running(); });
  const double ran = monotonic_s() - t_start;
  EXPECT_EQ(daemon_->wait_exit(1000), 0) << "gazestab did not end after --duration";
  // --duration is time: the periods run plus the periods missed (a starved guest misses many).
  const auto cycles = final_cycles(daemon_output());
  ASSERT_TRUE(cycles);
  const long periods = (*cycles)[0] + (*cycles)[1];
  std::printf("[ duration ] --duration %.0f s: exited %.1f s after start, %ld cycles + %ld missed periods\n", duration,
              ran, (*cycles)[0], (*cycles)[1]);
  EXPECT_GE(periods, std::lround(duration * 100.0));
  EXPECT_LE(periods, std::lround(duration * 100.0) + 50) << "--duration counted only the cycles that ran";
  check_safe_stop();
}

}  // namespace
}  // namespace gazestab
