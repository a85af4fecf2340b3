#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "sim/board_emulator.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "config/robot_loader.hpp"

namespace gazestab::boards {
namespace {

using icub_can::ControlMode;

const RobotDescription& robot() {
  static const RobotDescription r =
      load_robot_description(std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/robots/icub-v2.toml");
  return r;
}
const icub_can::JointCan& can(Joint j) { return robot().joint(j).can; }
double tick_deg_of(Joint j) { return 1.0 / std::fabs(can(j).encoder); }

struct BoardEmulatorSteps : ::testing::Test {
  BoardEmulator emu{robot()};

  void send(const hal::CanFrame& f) { emu.receive(f); }
  void run(int ms) {
    for (int i = 0; i < ms; ++i) {
      emu.step_1ms();
      emu.clear_outputs();
    }
  }
  void velocity_mode(Joint j) {
    send(icub_can::encode_set_control_mode(icub_can::axis_address(can(j)), ControlMode::velocity));
    ASSERT_EQ(emu.mode(j), ControlMode::velocity);
  }
  /// Streams VELOCITY_MOVE every `period` ms for `ms` ms (instant acceleration).
  void stream(Joint j, double v, int ms, int period = 10, double acc = 1e9) {
    for (int t = 0; t < ms; ++t) {
      if (t % period == 0) send(icub_can::velocity_move(can(j), v, acc));
      emu.step_1ms();
      emu.clear_outputs();
    }
  }
  double tick_deg(Joint j) const { return tick_deg_of(j); }
};

TEST_F(BoardEmulatorSteps, StartsIdleAtTheHomePose) {
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(emu.mode(static_cast<Joint>(j)), ControlMode::idle);
    EXPECT_NEAR(emu.position_deg(static_cast<Joint>(j)), 0.0, tick_deg(static_cast<Joint>(j)) / 256.0);
  }
  EmulatorOptions o;
  o.home_deg[index(Joint::neck_yaw)] = 12.5;
  BoardEmulator other(robot(), o);
  EXPECT_NEAR(other.position_deg(Joint::neck_yaw), 12.5, tick_deg(Joint::neck_yaw) / 256.0);
}

TEST_F(BoardEmulatorSteps, VelocityIntegrationMatchesCommandedSpeed) {
  for (const Joint j : {Joint::eyes_version, Joint::eyes_vergence, Joint::neck_pitch, Joint::neck_roll,
                        Joint::neck_yaw, Joint::eyes_tilt, Joint::torso_yaw, Joint::torso_roll, Joint::torso_pitch}) {
    SCOPED_TRACE(name(j));
    velocity_mode(j);
    const double v = j == Joint::eyes_vergence ? 10.0 : -10.0;  // vergence lives in [0, 50]
    const double p0 = emu.position_deg(j);
    stream(j, v, 1000);
    // Speed quantisation: the frame carries round(v * enc * 2^shift / 1000).
    const double v_q = icub_can::velocity_from_can(icub_can::velocity_to_can(v, can(j)), can(j));
    EXPECT_NEAR(emu.position_deg(j) - p0, v_q * 1.0, 1.0 / 256.0 * tick_deg(j) + 1e-9);
    EXPECT_NEAR(emu.velocity_deg_s(j), v_q, 1e-9);
    EXPECT_NEAR(v_q, v, 0.35);  // neck LSB = 0.343 deg/s
  }
}

TEST_F(BoardEmulatorSteps, BroadcastPositionIsTheQuantisedTruePosition) {
  velocity_mode(Joint::eyes_version);
  int seen = 0;
  for (int t = 0; t < 500; ++t) {
    if (t % 10 == 0) send(icub_can::velocity_move(can(Joint::eyes_version), 7.3, 1e9));
    emu.step_1ms();
    for (const auto& f : emu.outputs()) {
      if (const auto p = icub_can::decode_position(f); p && p->address == 3) {
        const double ticks_true = (emu.position_deg(Joint::eyes_version) - 45.0) * 568.88;  // zero -45
        EXPECT_EQ(p->ticks[0], static_cast<std::int32_t>(std::floor(ticks_true + 1e-9)));
        ++seen;
      }
    }
    emu.clear_outputs();
  }
  EXPECT_EQ(seen, 100);
}

TEST_F(BoardEmulatorSteps, AccelerationLimitRamps) {
  const Joint j = Joint::eyes_version;
  velocity_mode(j);
  const std::int16_t speed = 1456;  // ~10 deg/s
  const std::int16_t acc = 100;     // 2^-8 ticks/ms per ms
  for (int t = 1; t <= 20; ++t) {
    if (t % 10 == 1) send(icub_can::encode_velocity_move({3, 0}, speed, acc));
    emu.step_1ms();
    const double expected = std::min(t * acc, int{speed}) / 256.0 * 1000.0 / 568.88;
    EXPECT_NEAR(emu.velocity_deg_s(j), expected, 1e-9) << t;
  }
  // Down again toward zero at the same rate.
  send(icub_can::encode_velocity_move({3, 0}, 0, acc));
  emu.step_1ms();
  EXPECT_NEAR(emu.velocity_deg_s(j), (speed - acc) / 256.0 * 1000.0 / 568.88, 1e-9);
}

TEST_F(BoardEmulatorSteps, NoAccelerationSetRampsByOneLsbPerMs) {
  velocity_mode(Joint::eyes_version);
  send(icub_can::velocity_move(can(Joint::eyes_version), 10.0));  // acc 1
  run(50);
  EXPECT_NEAR(emu.velocity_deg_s(Joint::eyes_version), 50 / 256.0 * 1000.0 / 568.88, 1e-9);
}

TEST_F(BoardEmulatorSteps, WatchdogStopsTheJointAfterTheTimeout) {
  const Joint j = Joint::neck_yaw;
  velocity_mode(j);
  send(icub_can::velocity_move(can(j), 20.0, 1e9));
  run(100);  // 100 ms without a new VELOCITY_MOVE: still moving
  EXPECT_GT(emu.velocity_deg_s(j), 19.0);
  run(1);
  EXPECT_EQ(emu.velocity_deg_s(j), 0.0);
  const double stopped = emu.position_deg(j);
  run(50);
  EXPECT_EQ(emu.position_deg(j), stopped);
  // SET_VEL_TIMEOUT changes it.
  send(icub_can::encode_set_vel_timeout({2, 0}, 30));
  send(icub_can::velocity_move(can(j), 20.0, 1e9));
  run(30);
  EXPECT_GT(emu.velocity_deg_s(j), 19.0);
  run(1);
  EXPECT_EQ(emu.velocity_deg_s(j), 0.0);
}

TEST_F(BoardEmulatorSteps, VelocityMoveIgnoredOutsideVelocityMode) {
  const Joint j = Joint::eyes_tilt;
  send(icub_can::velocity_move(can(j), 20.0, 1e9));  // idle
  run(50);
  EXPECT_EQ(emu.position_deg(j), 0.0);
  send(icub_can::encode_set_control_mode({2, 1}, ControlMode::position));
  EXPECT_EQ(emu.mode(j), ControlMode::position);
  send(icub_can::velocity_move(can(j), 20.0, 1e9));
  run(50);
  EXPECT_EQ(emu.position_deg(j), 0.0);
  EXPECT_EQ(emu.counters().refused_mode, 2U);
  // SET_CONTROL_MODE with a DLC other than 2 is rejected.
  auto bad = icub_can::encode_set_control_mode({2, 1}, ControlMode::velocity);
  bad.dlc = 3;
  send(bad);
  EXPECT_EQ(emu.mode(j), ControlMode::position);
  EXPECT_EQ(emu.counters().bad_dlc, 1U);
}

TEST_F(BoardEmulatorSteps, ModeChangeAndStopTrajectoryZeroTheVelocity) {
  const Joint j = Joint::torso_yaw;
  velocity_mode(j);
  send(icub_can::velocity_move(can(j), 20.0, 1e9));
  run(5);
  send(icub_can::encode_stop_trajectory({5, 0}));
  run(1);
  EXPECT_EQ(emu.velocity_deg_s(j), 0.0);
  send(icub_can::velocity_move(can(j), 20.0, 1e9));
  run(5);
  send(icub_can::encode_set_control_mode({5, 0}, ControlMode::idle));
  run(1);
  EXPECT_EQ(emu.velocity_deg_s(j), 0.0);
  velocity_mode(j);
  run(5);
  EXPECT_EQ(emu.velocity_deg_s(j), 0.0);  // a new VELOCITY_MOVE is needed
}

TEST_F(BoardEmulatorSteps, LimitsStopTheJoint) {
  // neck_roll: encoder -11.375, limits [-20, 20] deg; moving +100 deg/s hits +20 in 0.2 s.
  const Joint j = Joint::neck_roll;
  velocity_mode(j);
  stream(j, 100.0, 400);
  EXPECT_NEAR(emu.position_deg(j), 20.0, tick_deg(j));
  EXPECT_EQ(emu.velocity_deg_s(j), 0.0);
  stream(j, -100.0, 600);
  EXPECT_NEAR(emu.position_deg(j), -20.0, tick_deg(j));
  // Vergence lower limit 0: cannot go negative from the home pose.
  velocity_mode(Joint::eyes_vergence);
  stream(Joint::eyes_vergence, -10.0, 100);
  EXPECT_NEAR(emu.position_deg(Joint::eyes_vergence), 0.0, tick_deg(Joint::eyes_vergence));
}

TEST_F(BoardEmulatorSteps, BroadcastPeriodsPerAddress) {
  std::map<std::uint32_t, int> count;
  for (int t = 0; t < 1000; ++t) {
    emu.step_1ms();
    for (const auto& f : emu.outputs()) ++count[f.id];
    emu.clear_outputs();
  }
  for (std::uint32_t id : {0x111U, 0x121U, 0x131U}) EXPECT_EQ(count[id], 200) << std::hex << id;
  for (std::uint32_t id : {0x151U, 0x161U}) EXPECT_EQ(count[id], 250) << std::hex << id;
  // STATUS once at start (then only on change / every 5 s).
  for (std::uint32_t id : {0x113U, 0x123U, 0x133U, 0x153U, 0x163U}) EXPECT_EQ(count[id], 1) << std::hex << id;
  EXPECT_EQ(count.size(), 10U);
}

TEST_F(BoardEmulatorSteps, StatusOnChangeAndEveryFiveSeconds) {
  run(10);
  send(icub_can::encode_set_control_mode({3, 1}, ControlMode::velocity));
  int status = 0;
  for (int t = 0; t < 10100; ++t) {
    emu.step_1ms();
    for (const auto& f : emu.outputs()) {
      if (const auto s = icub_can::decode_status(f); s && s->address == 3) {
        ++status;
        EXPECT_EQ(s->axes[1].mode, 0x02);
        EXPECT_EQ(s->axes[0].mode, 0x00);
      }
    }
    emu.clear_outputs();
  }
  EXPECT_EQ(status, 3);  // the change, then at 5 s and 10 s
}

TEST_F(BoardEmulatorSteps, BcastPolicySelectsBroadcasts) {
  send(icub_can::encode_set_bcast_policy({1, 0}, 0));
  int from1 = 0;
  for (int t = 0; t < 100; ++t) {
    emu.step_1ms();
    for (const auto& f : emu.outputs()) from1 += icub_can::id_source(f.id) == 1 ? 1 : 0;
    emu.clear_outputs();
  }
  EXPECT_EQ(from1, 0);
}

TEST_F(BoardEmulatorSteps, FirmwareVersionHandshakeIsAnswered) {
  send(icub_can::encode_get_firmware_version({3, 1}));
  ASSERT_EQ(emu.outputs().size(), 1U);
  const hal::CanFrame r = emu.outputs()[0];
  EXPECT_EQ(r.id, 0x030U);
  const auto v = icub_can::decode_firmware_version_reply(r);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->board_type, icub_can::BOARDTYPE_4DC);
  EXPECT_EQ(v->proto_major, 1);
  EXPECT_EQ(v->proto_minor, 6);
  EXPECT_TRUE(v->ack);
  EXPECT_EQ(r.data[0], 0x80 | 91);
  emu.clear_outputs();
  send(icub_can::encode_get_firmware_version({5, 0}, 2, 0));
  ASSERT_EQ(emu.outputs().size(), 1U);
  EXPECT_FALSE(icub_can::decode_firmware_version_reply(emu.outputs()[0])->ack);
}

TEST(BoardEmulator, RequireProtocolAckOption) {
  EmulatorOptions o;
  o.require_protocol_ack = true;
  BoardEmulator emu(robot(), o);
  emu.receive(icub_can::encode_set_control_mode({1, 0}, ControlMode::velocity));
  EXPECT_EQ(emu.mode(Joint::neck_pitch), ControlMode::idle);
  emu.receive(icub_can::encode_get_firmware_version({1, 0}));
  emu.receive(icub_can::encode_set_control_mode({1, 0}, ControlMode::velocity));
  EXPECT_EQ(emu.mode(Joint::neck_pitch), ControlMode::velocity);
}

TEST(BoardEmulator, AResetSilencesTheBoardsThenBringsThemBackAtPowerOn) {
  EmulatorOptions o;
  o.require_protocol_ack = true;
  BoardEmulator emu(robot(), o);
  const auto yaw = icub_can::axis_address(can(Joint::neck_yaw));
  emu.receive(icub_can::encode_get_firmware_version(yaw));
  emu.receive(icub_can::encode_set_control_mode(yaw, ControlMode::velocity));
  ASSERT_EQ(emu.mode(Joint::neck_yaw), ControlMode::velocity);
  ASSERT_EQ(emu.vel_shift(Joint::neck_yaw), can(Joint::neck_yaw).vel_shift);
  emu.receive(icub_can::velocity_move(can(Joint::neck_yaw), 10.0, 1e9));
  for (int i = 0; i < 100; ++i) emu.step_1ms();
  const double before = emu.position_deg(Joint::neck_yaw);
  ASSERT_GT(before, 0.5);
  emu.clear_outputs();

  emu.reset(true, 50);
  EXPECT_TRUE(emu.off());
  EXPECT_EQ(emu.mode(Joint::neck_yaw), ControlMode::idle);
  emu.receive(icub_can::encode_get_firmware_version(yaw));  // off: unheard, unanswered
  for (int i = 0; i < 50; ++i) emu.step_1ms();
  EXPECT_TRUE(emu.outputs().empty());
  EXPECT_FALSE(emu.off());
  EXPECT_EQ(emu.counters().while_off, 1U);
  EXPECT_EQ(emu.counters().resets, 1U);
  // Back: broadcasting again (its STATUS too), the firmware's defaults, the joint where it was.
  for (int i = 0; i < 10; ++i) emu.step_1ms();
  bool position = false;
  bool status = false;
  for (const auto& f : emu.outputs()) {
    position = position || icub_can::decode_position(f).has_value();
    status = status || icub_can::decode_status(f).has_value();
  }
  EXPECT_TRUE(position);
  EXPECT_TRUE(status);
  EXPECT_EQ(emu.vel_shift(Joint::neck_yaw), icub_can::FIRMWARE_VEL_SHIFT);
  EXPECT_NEAR(emu.position_deg(Joint::neck_yaw), before, tick_deg_of(Joint::neck_yaw));
  // The protocol ack was lost: idle until handshaken again.
  emu.receive(icub_can::encode_set_control_mode(yaw, ControlMode::velocity));
  EXPECT_EQ(emu.mode(Joint::neck_yaw), ControlMode::idle);
  emu.receive(icub_can::encode_get_firmware_version(yaw));
  emu.receive(icub_can::encode_set_control_mode(yaw, ControlMode::velocity));
  EXPECT_EQ(emu.mode(Joint::neck_yaw), ControlMode::velocity);
  // Without firmware defaults, the configured shift comes back.
  emu.reset(false);
  EXPECT_EQ(emu.vel_shift(Joint::neck_yaw), can(Joint::neck_yaw).vel_shift);
}

TEST(BoardEmulator, IgnoresFramesForOtherAddressesAndBroadcasts) {
  BoardEmulator emu(robot());
  emu.receive(icub_can::encode_set_control_mode({4, 0}, ControlMode::velocity));
  emu.receive(icub_can::encode_position({1, {100, 200}}));
  EXPECT_EQ(emu.counters().received, 0U);
  EXPECT_TRUE(emu.outputs().empty());
}

}  // namespace
}  // namespace gazestab::boards
