#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <vector>

#include "config/robot_loader.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"

namespace gazestab::icub_can {
namespace {

const RobotDescription& robot() {
  static const RobotDescription r =
      load_robot_description(std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/robots/icub-v2.toml");
  return r;
}

std::vector<std::uint8_t> bytes(const CanFrame& f) { return {f.data.begin(), f.data.begin() + f.dlc}; }

TEST(IcubCanCodec, WorkedExampleEyesVersion10DegPerS) {
  const CanFrame f = velocity_move(robot().joint(Joint::eyes_version).can, 10.0);
  EXPECT_EQ(f.id, 0x003U);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{0x1C, 0xB0, 0x05, 0x01, 0x00}));
}

/// Expected bytes computed independently of the codec, straight from §3's formula and §1.3's layout.
std::vector<std::uint8_t> expected_velocity_move(const JointCan& c, double v, double a) {
  const double sv = std::round(v * c.encoder * std::pow(2.0, c.vel_shift) / 1000.0);
  const long speed = std::lround(std::fmax(-32767.0, std::fmin(32767.0, sv)));
  const double sa = std::round(a * std::fabs(c.encoder) * std::pow(2.0, c.vel_shift) / 1e6);
  const long acc = std::lround(std::fmax(1.0, std::fmin(32767.0, sa)));
  const auto u_speed = static_cast<unsigned long>(speed) & 0xFFFFUL;
  const auto u_acc = static_cast<unsigned long>(acc) & 0xFFFFUL;
  return {static_cast<std::uint8_t>(28 + (c.axis == 1 ? 128 : 0)), static_cast<std::uint8_t>(u_speed % 256),
          static_cast<std::uint8_t>(u_speed / 256), static_cast<std::uint8_t>(u_acc % 256),
          static_cast<std::uint8_t>(u_acc / 256)};
}

TEST(IcubCanCodec, VelocityMoveByteExactForEveryJoint) {
  const double speeds[] = {0.0, 0.5, 10.0, -10.0, 33.3, -123.4, 300.0, -300.0, 20000.0, -20000.0};
  const double accels[] = {kNoAccel, 100.0, 5000.0, 1e9};
  for (int j = 0; j < kNumJoints; ++j) {
    const JointCan& c = robot().joints[static_cast<std::size_t>(j)].can;
    for (double v : speeds) {
      for (double a : accels) {
        const CanFrame f = velocity_move(c, v, a);
        SCOPED_TRACE(::testing::Message() << kJointNames[static_cast<std::size_t>(j)] << " v=" << v << " a=" << a);
        EXPECT_EQ(f.id, c.address);
        EXPECT_EQ(f.dlc, 5);
        EXPECT_EQ(bytes(f), expected_velocity_move(c, v, a));
      }
    }
  }
}

TEST(IcubCanCodec, VelocityMoveGoldenFrames) {
  const auto& r = robot();
  // neck_pitch: 10 * 11.375 * 256 / 1000 = 29.12 -> 29 = 0x001D on address 1 axis 0.
  EXPECT_EQ(bytes(velocity_move(r.joint(Joint::neck_pitch).can, 10.0)),
            (std::vector<std::uint8_t>{0x1C, 0x1D, 0x00, 0x01, 0x00}));
  // neck_roll has a negative encoder: -29 = 0xFFE3, axis bit set.
  EXPECT_EQ(bytes(velocity_move(r.joint(Joint::neck_roll).can, 10.0)),
            (std::vector<std::uint8_t>{0x9C, 0xE3, 0xFF, 0x01, 0x00}));
  // eyes_vergence -10 deg/s: -10 * 284.44 * 0.256 = -728.17 -> -728 = 0xFD28.
  EXPECT_EQ(bytes(velocity_move(r.joint(Joint::eyes_vergence).can, -10.0)),
            (std::vector<std::uint8_t>{0x9C, 0x28, 0xFD, 0x01, 0x00}));
  // Saturation to +-32767 (not -32768).
  EXPECT_EQ(bytes(velocity_move(r.joint(Joint::eyes_version).can, -1000.0)),
            (std::vector<std::uint8_t>{0x1C, 0x01, 0x80, 0x01, 0x00}));
  // Acceleration 1000 deg/s^2 on version: 1000 * 568.88 * 256 / 1e6 = 145.63 -> 146 = 0x92.
  EXPECT_EQ(bytes(velocity_move(r.joint(Joint::eyes_version).can, 10.0, 1000.0)),
            (std::vector<std::uint8_t>{0x1C, 0xB0, 0x05, 0x92, 0x00}));
  // Torso pitch: address 6 axis 1.
  const CanFrame t = velocity_move(r.joint(Joint::torso_pitch).can, 10.0);
  EXPECT_EQ(t.id, 0x006U);
  EXPECT_EQ(t.data[0], 0x9C);
}

TEST(IcubCanCodec, UnitRoundTrips) {
  const JointCan& v = robot().joint(Joint::eyes_version).can;
  EXPECT_NEAR(velocity_from_can(velocity_to_can(10.0, v), v), 10.0, 0.0069);
  const JointCan& roll = robot().joint(Joint::neck_roll).can;
  EXPECT_EQ(deg_to_ticks(0.0, roll), 2048);  // (0 - 180) * -11.375
  EXPECT_NEAR(ticks_to_deg(deg_to_ticks(12.3, roll), roll), 12.3, 1.0 / 11.375);
  EXPECT_EQ(accel_to_can(kNoAccel, v), 1);
  EXPECT_EQ(accel_to_can(-5.0, v), 1);
}

/// The kept factors (a decoder reading every frame) give the bits of the conversions written out:
/// every joint of the robot, inverted encoders among them, and shifts up to 15, over every int16.
TEST(IcubCanCodec, KeptFactorsConvertAsTheJointsUnits) {
  std::vector<JointCan> joints;
  for (const auto& spec : robot().joints) joints.push_back(spec.can);
  for (std::uint8_t shift = 0; shift < 16; ++shift) joints.push_back({1, 0, -284.44, 0.0, shift});
  for (const JointCan& c : joints) {
    const double two_shift = std::ldexp(1.0, c.vel_shift);
    const double velocity = velocity_factor(c);
    const double accel = accel_factor(c);
    for (int v = -32768; v <= 32767; ++v) {
      const double x = v;
      ASSERT_EQ(velocity_from_can(x, velocity), x * 1000.0 / (c.encoder * two_shift)) << v;
      ASSERT_EQ(velocity_from_can(x, c), velocity_from_can(x, velocity)) << v;
      ASSERT_EQ(accel_from_can(x, accel), v > 0 ? x * 1e6 / (std::fabs(c.encoder) * two_shift) : 0.0) << v;
      ASSERT_EQ(accel_from_can(x, c), accel_from_can(x, accel)) << v;
    }
    for (const double deg_s : {0.0, 0.1, -0.1, 10.0, -33.3, 1e3, -1e9}) {
      ASSERT_EQ(velocity_to_can(deg_s, velocity), velocity_to_can(deg_s, c)) << deg_s;
    }
  }
}

/// The codec rounds as std::round does (halves away from zero), saturated, NaN to 0.
TEST(IcubCanCodec, TicksRoundHalvesAwayFromZeroAndSaturate) {
  const JointCan unit{};  // 1 tick per degree, no offset
  constexpr double hi = 2147483647.0;
  for (const double deg : {0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994, 7.0,
                           -7.25, 1e6 + 0.5, hi - 0.5, hi + 0.4, hi + 0.6, -hi - 0.6, 1e300, -1e300}) {
    const auto expected = static_cast<std::int32_t>(std::clamp(std::round(deg), -hi, hi));
    EXPECT_EQ(deg_to_ticks(deg, unit), expected) << deg;
  }
  EXPECT_EQ(deg_to_ticks(std::nan(""), unit), 0);
}

/// std::round then the clamp to +-max, NaN to 0: what saturate_round answers without the clamps.
template <typename Int>
void expect_rounds_as_clamped_round(double x) {
  constexpr double hi = static_cast<double>(std::numeric_limits<Int>::max());
  const Int expected = std::isnan(x) ? 0 : static_cast<Int>(std::clamp(std::round(x), -hi, hi));
  EXPECT_EQ(detail::saturate_round<Int>(x), expected) << x;
}

TEST(IcubCanCodec, SaturatedRoundingIsTheClampedRound) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (const double hi : {32767.0, 2147483647.0}) {
    for (const double x : {0.0, -0.0, 0.5, -0.5, 0.49999999999999994, -2.5, hi, -hi, hi - 0.5, -hi + 0.5,
                           std::nextafter(hi, 0.0), std::nextafter(-hi, 0.0), hi + 0.4, hi + 0.5,
                           -hi - 0.5, hi + 1.0, -hi - 1.6, 1e300, -1e300, inf, -inf, std::nan("")}) {
      expect_rounds_as_clamped_round<std::int16_t>(x);
      expect_rounds_as_clamped_round<std::int32_t>(x);
    }
  }
  for (int k = -8 * 32770; k <= 8 * 32770; ++k) expect_rounds_as_clamped_round<std::int16_t>(k / 8.0);
}

TEST(IcubCanCodec, OtherCommandsGolden) {
  const AxisAddress vergence{3, 1};
  EXPECT_EQ(bytes(encode_set_control_mode(vergence, ControlMode::velocity)), (std::vector<std::uint8_t>{0x89, 0x02}));
  EXPECT_EQ(bytes(encode_set_vel_shift({1, 0}, 8)), (std::vector<std::uint8_t>{74, 8, 0}));
  EXPECT_EQ(bytes(encode_set_vel_timeout({1, 1}, 100)), (std::vector<std::uint8_t>{74 + 12 + 128, 100, 0}));
  EXPECT_EQ(bytes(encode_set_bcast_policy({2, 0}, BCAST_HEAD_DEFAULT)),
            (std::vector<std::uint8_t>{73, 0x35, 0, 0, 0}));
  EXPECT_EQ(bytes(encode_get_firmware_version({5, 0})), (std::vector<std::uint8_t>{91, 1, 6}));
  EXPECT_EQ(bytes(encode_stop_trajectory({6, 1})), (std::vector<std::uint8_t>{46 + 128}));
  EXPECT_EQ(bytes(encode_set_min_position({2, 0}, -5000)), (std::vector<std::uint8_t>{64, 0x78, 0xEC, 0xFF, 0xFF}));
  EXPECT_EQ(encode_set_control_mode(vergence, ControlMode::idle).id, 0x003U);
}

TEST(IcubCanCodec, IdLayoutRoundTrips) {
  for (unsigned cls = 0; cls < 8; ++cls) {
    for (std::uint8_t src = 0; src < 16; ++src) {
      for (std::uint8_t dst = 0; dst < 16; ++dst) {
        const auto id = make_id(static_cast<MsgClass>(cls), src, dst);
        EXPECT_LE(id, ID_MAX);
        EXPECT_EQ(static_cast<unsigned>(id_class(id)), cls);
        EXPECT_EQ(id_source(id), src);
        EXPECT_EQ(id_dest_or_type(id), dst);
        EXPECT_EQ(id, (cls << 8) | (static_cast<unsigned>(src) << 4) | dst);
      }
    }
  }
}

TEST(IcubCanCodec, AVelocityMoveWithItsSpeedSetIsTheFrameEncodedWithIt) {
  for (const AxisAddress a : {AxisAddress{1, 0}, AxisAddress{3, 1}}) {
    const CanFrame zero = encode_velocity_move(a, 0, 77);
    for (const std::int16_t speed : {std::int16_t{0}, std::int16_t{1}, std::int16_t{-1}, std::int16_t{255},
                                     std::int16_t{256}, std::int16_t{-1234}, std::int16_t{32767},
                                     std::int16_t{-32768}}) {
      CanFrame f = zero;
      set_velocity_move_speed(f, speed);
      const CanFrame want = encode_velocity_move(a, speed, 77);
      EXPECT_EQ(f.id, want.id);
      EXPECT_EQ(f.dlc, want.dlc);
      EXPECT_EQ(f.data, want.data) << speed;
      EXPECT_EQ(decode_polling(f)->i16(0), speed);
    }
  }
}

TEST(IcubCanCodec, PollingDecoderReadsBackEveryEncoder) {
  const AxisAddress a{3, 1};
  auto m = decode_polling(encode_velocity_move(a, -1234, 77));
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->is(Cmd::VELOCITY_MOVE));
  EXPECT_EQ(m->target(), a);
  EXPECT_EQ(m->source, HOST_ADDRESS);
  EXPECT_EQ(m->nargs, 4);
  EXPECT_EQ(m->i16(0), -1234);
  EXPECT_EQ(m->i16(2), 77);
  EXPECT_EQ(m->i16(6), 0);  // out of range reads as 0, never past the payload
  m = decode_polling(encode_set_bcast_policy(a, 0xDEADBEEF));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->u32(0), 0xDEADBEEFU);
  m = decode_polling(encode_set_min_position(a, -5000));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->i32(0), -5000);
  EXPECT_EQ(command_name(m->cmd), "SET_MIN_POSITION");
  CanFrame periodic;
  periodic.id = 0x111;
  periodic.dlc = 8;
  EXPECT_FALSE(decode_polling(periodic));
  CanFrame empty;
  empty.id = 0x003;
  EXPECT_FALSE(decode_polling(empty));
}

TEST(IcubCanCodec, FirmwareVersionHandshake) {
  const FirmwareVersion v{BOARDTYPE_4DC, 0x02, 0x15, 0, 1, 6, true};
  const CanFrame f = encode_firmware_version_reply({3, 1}, HOST_ADDRESS, v);
  EXPECT_EQ(f.id, 0x030U);
  EXPECT_EQ(bytes(f), (std::vector<std::uint8_t>{91 + 128, 3, 0x02, 0x15, 0, 1, 6, 1}));
  const auto back = decode_firmware_version_reply(f);
  ASSERT_TRUE(back);
  EXPECT_EQ(*back, v);
  EXPECT_FALSE(decode_firmware_version_reply(encode_get_firmware_version({3, 1})));  // DLC 3 request
}

TEST(IcubCanCodec, PositionBroadcastGolden) {
  CanFrame f;
  f.id = 0x131;
  f.dlc = 8;
  f.data = {0xE8, 0x03, 0x00, 0x00, 0x18, 0xFC, 0xFF, 0xFF};  // +1000, -1000
  const auto p = decode_position(f);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->address, 3);
  EXPECT_EQ(p->ticks[0], 1000);
  EXPECT_EQ(p->ticks[1], -1000);
  const CanFrame back = encode_position(*p);
  EXPECT_EQ(back.id, f.id);
  EXPECT_EQ(back.data, f.data);
  // Degrees: version ticks/568.88 + 45; vergence ticks/284.44.
  const JointMap map(robot());
  EXPECT_NEAR(ticks_to_deg(p->ticks[0], map.can(Joint::eyes_version)), 1000.0 / 568.88 + 45.0, 1e-12);
  EXPECT_NEAR(ticks_to_deg(p->ticks[1], map.can(Joint::eyes_vergence)), -1000.0 / 284.44, 1e-12);
  f.dlc = 7;
  EXPECT_FALSE(decode_position(f));
  f.dlc = 8;
  f.id = 0x133;
  EXPECT_FALSE(decode_position(f));
}

TEST(IcubCanCodec, StatusBroadcastGolden) {
  CanFrame f;
  f.id = 0x123;
  f.dlc = 8;
  f.data = {0x08, 0x02, 0x00, 0xA0, 0x01, 0x02, 0x03, 0x04};
  const auto s = decode_status(f);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->address, 2);
  EXPECT_EQ(s->axes[0], (AxisStatus{0x08, 0x02}));
  EXPECT_EQ(s->axes[1], (AxisStatus{0x00, 0xA0}));
  EXPECT_EQ(control_mode_name(s->axes[0].mode), "velocity");
  EXPECT_EQ(control_mode_name(s->axes[1].mode), "hwFault");
  EXPECT_EQ(s->can_status, 1);
  EXPECT_EQ(s->rx_errors, 4);
  EXPECT_EQ(encode_status(*s).data, f.data);
  EXPECT_EQ(control_mode_from_name("velocity"), ControlMode::velocity);
  EXPECT_FALSE(control_mode_from_name("bogus"));
}

TEST(IcubCanCodec, JointMapFromRobotDescription) {
  const JointMap map(robot());
  EXPECT_EQ(map.joint_at({3, 0}), Joint::eyes_version);
  EXPECT_EQ(map.joint_at({3, 1}), Joint::eyes_vergence);
  EXPECT_EQ(map.joint_at({1, 1}), Joint::neck_roll);
  EXPECT_EQ(map.joint_at({6, 0}), Joint::torso_roll);
  EXPECT_FALSE(map.joint_at({5, 1}));  // unused torso axis
  EXPECT_FALSE(map.joint_at({15, 1}));
  EXPECT_EQ(map.address_of(Joint::torso_pitch), (AxisAddress{6, 1}));
  EXPECT_EQ(joint_from_name("neck_yaw"), Joint::neck_yaw);
  EXPECT_FALSE(joint_from_name("left_pan"));
}

}  // namespace
}  // namespace gazestab::icub_can
