// The CAN-ID table of loop::FrameDecoder against the codec's decoders: over every 11-bit ID and
// DLC, a frame counts once, as a POSITION broadcast exactly when decode_position accepts it and
// as a STATUS exactly when decode_status does (or it is a GET_CONTROL_MODE reply); and each kind
// lands on the joints of the board its ID names.
#include <gtest/gtest.h>

#include <bit>
#include <filesystem>
#include <random>
#include <vector>

#include "config/robot_loader.hpp"
#include "loop/joint_feedback.hpp"

namespace gazestab::loop {
namespace {

using icub_can::Cmd;

const RobotDescription& robot() {
  static const RobotDescription r =
      load_robot_description(std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/robots/icub-v2.toml");
  return r;
}

struct Rig {
  JointMap map{robot()};
  FrameDecoder decoder{map};
  EncoderPlausibility encoders{robot(), EncoderPlausibilityParams{}};
  JointFeedback fb;
  void apply(const hal::CanFrame& f, std::int64_t rx_ns = 1'000'000'000) { decoder.apply(f, rx_ns, encoders, fb); }
};

std::uint64_t total(const JointFeedback::Counters& c) {
  return c.positions + c.statuses + c.torso_commands + c.firmware_replies + c.foreign_commands + c.other;
}

hal::CanFrame frame(std::uint32_t id, std::uint8_t dlc, std::uint8_t data0) {
  hal::CanFrame f;
  f.id = id;
  f.dlc = dlc;
  f.data = {data0, 0x10, 0x20, 0x30, 0x40, 0x50, 0x60, 0x70};
  return f;
}

TEST(FrameDecoder, CountsEveryFrameOnceAsTheDecodersClassifyIt) {
  Rig rig;
  for (std::uint32_t id = 0; id <= icub_can::ID_MAX + 2; ++id) {
    for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
      for (const std::uint8_t data0 : {std::uint8_t{0x01}, std::uint8_t{0x9C}, std::uint8_t{0x5B}}) {
        const hal::CanFrame f = frame(id, dlc, data0);
        const auto before = rig.fb.counters;
        rig.apply(f);
        const auto& after = rig.fb.counters;
        ASSERT_EQ(total(after), total(before) + 1) << std::hex << id << " dlc " << int{dlc};
        EXPECT_EQ(after.positions - before.positions, icub_can::decode_position(f) ? 1U : 0U);
        const auto m = icub_can::decode_polling(f);
        const bool mode_reply = m && m->is(Cmd::GET_CONTROL_MODE) && after.statuses > before.statuses;
        EXPECT_EQ(after.statuses - before.statuses, icub_can::decode_status(f) || mode_reply ? 1U : 0U);
        if (after.other > before.other) continue;
        EXPECT_TRUE(icub_can::decode_position(f) || icub_can::decode_status(f) || m);
      }
    }
  }
}

TEST(FrameDecoder, PutsEachKindOnTheJointsItsIdNames) {
  Rig rig;
  const auto at = [](Joint j) { return static_cast<std::size_t>(index(j)); };
  // POSITION of board 3 (eyes version, vergence): -25000 and 1000 ticks.
  hal::CanFrame p = frame(icub_can::periodic_id(3, icub_can::PeriodicType::POSITION), 8, 0);
  p.data = {0x58, 0x9E, 0xFF, 0xFF, 0xE8, 0x03, 0x00, 0x00};
  rig.apply(p);
  EXPECT_DOUBLE_EQ(rig.fb.q_deg[at(Joint::eyes_version)], -25000.0 / 568.88 + 45.0);
  EXPECT_DOUBLE_EQ(rig.fb.q_deg[at(Joint::eyes_vergence)], 1000.0 / 284.44);
  EXPECT_EQ(rig.fb.q_stamp_ns[at(Joint::neck_pitch)], kNever);
  // STATUS of board 1 (neck pitch, roll).
  hal::CanFrame s = frame(icub_can::periodic_id(1, icub_can::PeriodicType::STATUS), 8, 0x08);
  s.data[1] = 0x02;
  s.data[3] = 0xA0;
  rig.apply(s);
  EXPECT_EQ(rig.fb.fault[at(Joint::neck_pitch)], 0x08);
  EXPECT_EQ(rig.fb.mode[at(Joint::neck_pitch)], 0x02);
  EXPECT_EQ(rig.fb.mode[at(Joint::neck_roll)], 0xA0);
  EXPECT_FALSE(rig.fb.status_seen[at(Joint::eyes_tilt)]);
  // Another host's VELOCITY_MOVE to torso pitch (board 6, axis 1), and to eyes tilt (board 2, axis 1).
  rig.apply(icub_can::velocity_move(robot().joint(Joint::torso_pitch).can, 10.0));
  EXPECT_NEAR(rig.fb.torso_cmd_deg_s[at(Joint::torso_pitch)], 10.0, 0.2);  // 0.34 deg/s a unit
  EXPECT_EQ(rig.fb.counters.torso_commands, 1U);
  rig.apply(icub_can::velocity_move(robot().joint(Joint::eyes_tilt).can, 5.0));
  EXPECT_EQ(rig.fb.foreign[static_cast<std::size_t>(HeadGroup::eyes)].joint, index(Joint::eyes_tilt));
  EXPECT_EQ(rig.fb.counters.foreign_commands, 1U);
  // GET_CONTROL_MODE and GET_FIRMWARE_VERSION replies of neck yaw (board 2, axis 0).
  const icub_can::AxisAddress yaw = rig.map.address_of(Joint::neck_yaw);
  rig.apply(icub_can::encode_control_mode_reply(yaw, 0, icub_can::ControlMode::velocity), 7);
  EXPECT_EQ(rig.fb.mode[at(Joint::neck_yaw)], static_cast<std::uint8_t>(icub_can::ControlMode::velocity));
  EXPECT_EQ(rig.fb.mode_stamp_ns[at(Joint::neck_yaw)], 7);
  rig.apply(icub_can::encode_firmware_version_reply(yaw, 0, {}), 9);
  EXPECT_EQ(rig.fb.firmware_stamp_ns[at(Joint::neck_yaw)], 9);
  EXPECT_EQ(rig.fb.firmware_stamp_ns[at(Joint::eyes_tilt)], kNever);
  EXPECT_EQ(rig.fb.counters.other, 0U);
}

/// The shortcut for a broadcast repeating the accepted ticks (no conversion, no judgement beyond
/// a pending jump) against judging every axis' degrees, as the decoder did before it: a random
/// walk of the neck's ticks at rest, stepping, jumping (re-zeroed encoders, garbage) and leaving
/// the limits; after every frame the same positions, stamps, counters and verdicts, bit for bit.
TEST(FrameDecoder, RepeatedTicksAreJudgedAsTheirDegreesWouldBe) {
  Rig rig;
  EncoderPlausibility reference{robot(), EncoderPlausibilityParams{}};
  JointFeedback expected;
  const std::array<Joint, 2> joints{Joint::neck_pitch, Joint::neck_roll};  // board 1's axes
  constexpr std::int32_t kMid = 2048;  // 0 deg of both (11.375 ticks a degree, zero 180)
  std::array<std::int32_t, 2> walk{kMid, kMid};
  std::array<std::int32_t, 2> ticks{};
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pick(0, 999);
  std::uniform_int_distribution<std::int32_t> step(-3, 3);
  std::uniform_int_distribution<std::int32_t> jump(-200, 200);  // beyond 4 deg: a jump
  std::int64_t rx_ns = 1'000'000'000;
  int repeats = 0;
  for (int n = 0; n < 40000; ++n, rx_ns += 5'000'000) {
    for (std::size_t axis = 0; axis < 2; ++axis) {
      const int p = pick(rng);
      std::int32_t& w = walk[axis];
      if (p < 600) {
        ++repeats;
      } else if (p < 990) {
        w += step(rng);
      } else if (p < 995) {
        w += jump(rng);  // re-zeroed: it stays there
      }
      w = std::clamp(w, kMid - 230, kMid + 230);
      ticks[axis] = p >= 995 ? 1 << 30 : w;  // a garbled frame, once
    }
    rig.apply(icub_can::encode_position({1, ticks}), rx_ns);
    for (std::size_t axis = 0; axis < 2; ++axis) {
      const auto i = static_cast<std::size_t>(index(joints[axis]));
      const double q_deg = icub_can::ticks_to_deg(ticks[axis], robot().joint(joints[axis]).can);
      const auto v = reference.judge(joints[axis], q_deg, rx_ns, expected.q_deg[i], expected.q_stamp_ns[i]);
      if (v == EncoderPlausibility::Verdict::accept || v == EncoderPlausibility::Verdict::reanchored) {
        expected.q_deg[i] = q_deg;
        expected.q_stamp_ns[i] = rx_ns;
      }
      ASSERT_EQ(rig.fb.q_deg[i], expected.q_deg[i]) << n;
      ASSERT_EQ(rig.fb.q_stamp_ns[i], expected.q_stamp_ns[i]) << n;
      ASSERT_EQ(rig.fb.position_rx_ns[i], rx_ns) << n;
    }
    const auto& c = rig.encoders.counters();
    const auto& r = reference.counters();
    ASSERT_EQ(c.out_of_limits, r.out_of_limits) << n;
    ASSERT_EQ(c.jumps, r.jumps) << n;
    ASSERT_EQ(c.reanchors, r.reanchors) << n;
    ASSERT_EQ(rig.encoders.implausible_mask(), reference.implausible_mask()) << n;
  }
  // Every path was taken.
  EXPECT_GT(repeats, 10000);
  EXPECT_GT(reference.counters().out_of_limits, 100U);
  EXPECT_GT(reference.counters().jumps, 100U);
  EXPECT_GT(reference.counters().reanchors, 10U);
}

/// Every field of the feedback and the plausibility's counts, for the batch comparison.
void expect_same(const Rig& a, const Rig& b, int n) {
  const JointFeedback& x = a.fb;
  const JointFeedback& y = b.fb;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    ASSERT_EQ(std::bit_cast<std::uint64_t>(x.q_deg[i]), std::bit_cast<std::uint64_t>(y.q_deg[i])) << n;
    ASSERT_EQ(x.q_stamp_ns[i], y.q_stamp_ns[i]) << n;
    ASSERT_EQ(x.q_ticks[i], y.q_ticks[i]) << n;
    ASSERT_EQ(x.position_rx_ns[i], y.position_rx_ns[i]) << n;
    ASSERT_EQ(x.mode[i], y.mode[i]) << n;
    ASSERT_EQ(x.fault[i], y.fault[i]) << n;
    ASSERT_EQ(x.mode_stamp_ns[i], y.mode_stamp_ns[i]) << n;
    ASSERT_EQ(x.status_seen[i], y.status_seen[i]) << n;
    ASSERT_EQ(x.firmware_stamp_ns[i], y.firmware_stamp_ns[i]) << n;
  }
  for (std::size_t i = 0; i < kNumTorsoJoints; ++i) {
    ASSERT_EQ(x.torso_cmd_deg_s[i], y.torso_cmd_deg_s[i]) << n;
    ASSERT_EQ(x.torso_cmd_accel_deg_s2[i], y.torso_cmd_accel_deg_s2[i]) << n;
    ASSERT_EQ(x.torso_cmd_stamp_ns[i], y.torso_cmd_stamp_ns[i]) << n;
  }
  for (std::size_t g = 0; g < kNumHeadGroups; ++g) {
    ASSERT_EQ(x.foreign[g].stamp_ns, y.foreign[g].stamp_ns) << n;
    ASSERT_EQ(x.foreign[g].joint, y.foreign[g].joint) << n;
    ASSERT_EQ(x.foreign[g].command, y.foreign[g].command) << n;
  }
  ASSERT_EQ(x.counters.positions, y.counters.positions) << n;
  ASSERT_EQ(x.counters.statuses, y.counters.statuses) << n;
  ASSERT_EQ(x.counters.torso_commands, y.counters.torso_commands) << n;
  ASSERT_EQ(x.counters.firmware_replies, y.counters.firmware_replies) << n;
  ASSERT_EQ(x.counters.foreign_commands, y.counters.foreign_commands) << n;
  ASSERT_EQ(x.counters.other, y.counters.other) << n;
  ASSERT_EQ(a.encoders.counters().out_of_limits, b.encoders.counters().out_of_limits) << n;
  ASSERT_EQ(a.encoders.counters().jumps, b.encoders.counters().jumps) << n;
  ASSERT_EQ(a.encoders.counters().reanchors, b.encoders.counters().reanchors) << n;
  ASSERT_EQ(a.encoders.implausible_mask(), b.encoders.implausible_mask()) << n;
}

/// A cycle's batch decoded in one call against its frames one by one, each at its own stamp:
/// batches of 0-40 frames of every board's POSITION broadcasts (a random walk of the ticks, with
/// jumps and garbage), STATUS, replies and commands to our joints, and hostile frames (random
/// IDs, DLCs and bytes); after every batch the same feedback, counts and verdicts, bit for bit.
TEST(FrameDecoder, BatchDecodesAsItsFramesOneByOne) {
  Rig batched;
  Rig single;
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> pick(0, 99);
  std::uniform_int_distribution<int> count(0, 40);
  std::uniform_int_distribution<std::int32_t> step(-40, 40);
  std::uniform_int_distribution<std::uint32_t> any_id(0, 0x7FF);
  std::uniform_int_distribution<int> any_byte(0, 255);
  std::uniform_int_distribution<int> any_dlc(0, 9);
  std::uniform_int_distribution<std::int64_t> gap(0, 3'000'000);
  std::array<std::array<std::int32_t, 2>, 16> mid{};  // by board address: 0 deg where a joint is
  for (int j = 0; j < kNumJoints; ++j) {
    const icub_can::JointCan& can = robot().joint(static_cast<Joint>(j)).can;
    mid[can.address][can.axis] = icub_can::deg_to_ticks(0.0, can);
  }
  auto walk = mid;
  std::vector<hal::CanFrame> frames;
  std::int64_t rx_ns = 1'000'000'000;
  for (int n = 0; n < 4000; ++n) {
    frames.clear();
    for (int k = count(rng); k > 0; --k) {
      const int p = pick(rng);
      const auto board = static_cast<std::uint8_t>(1 + pick(rng) % 8);
      hal::CanFrame f;
      if (p < 60) {
        auto& w = walk[board];
        for (std::size_t axis = 0; axis < 2; ++axis) {
          std::int32_t& t = w[axis];
          t = p < 2 ? t + 20 * step(rng) : pick(rng) < 50 ? t : t + step(rng);  // a jump, rest, a move
          t = std::clamp(t, mid[board][axis] - 400, mid[board][axis] + 400);
        }
        f = icub_can::encode_position({board, w});
        if (p == 2) f.data[3] = 0x7F;  // garbage ticks, once
      } else if (p < 70) {
        f = frame(icub_can::periodic_id(board, icub_can::PeriodicType::STATUS), 8,
                  static_cast<std::uint8_t>(any_byte(rng)));
        f.data[1] = static_cast<std::uint8_t>(pick(rng) % 8);
      } else if (p < 80) {
        const auto j = static_cast<Joint>(pick(rng) % kNumJoints);
        f = p < 75 ? icub_can::velocity_move(robot().joint(j).can, step(rng))
                   : icub_can::encode_firmware_version_reply(batched.map.address_of(j), 0, {});
      } else if (p < 85) {
        f = icub_can::encode_control_mode_reply(batched.map.address_of(static_cast<Joint>(pick(rng) % kNumJoints)),
                                                0, icub_can::ControlMode::velocity);
      } else {
        f.id = any_id(rng);
        f.dlc = static_cast<std::uint8_t>(any_dlc(rng));
        for (auto& b : f.data) b = static_cast<std::uint8_t>(any_byte(rng));
      }
      rx_ns += gap(rng);
      f.rx_time_ns = rx_ns;
      frames.push_back(f);
    }
    batched.decoder.apply(frames, batched.encoders, batched.fb);
    for (const auto& f : frames) single.decoder.apply(f, f.rx_time_ns, single.encoders, single.fb);
    expect_same(batched, single, n);
    if (HasFatalFailure()) return;
  }
  // Every kind was decoded and judged.
  const auto& c = batched.fb.counters;
  EXPECT_GT(c.positions, 10000U);
  EXPECT_GT(c.statuses, 1000U);
  EXPECT_GT(c.torso_commands + c.foreign_commands, 1000U);
  EXPECT_GT(c.firmware_replies, 100U);
  EXPECT_GT(c.other, 1000U);
  EXPECT_GT(batched.encoders.counters().jumps, 100U);
  EXPECT_GT(batched.encoders.counters().out_of_limits, 100U);
}

}  // namespace
}  // namespace gazestab::loop
