// Operator commands through the ControlChannel, in lockstep with the simulated head: disable
// zeroes every reference and leaves the head boards in position mode with nothing more sent to
// them while the sensors are still read; enable runs the boards' enable sequence again and
// stabilization resumes; a source switch and hold take effect at the next cycle; the state
// comes out whole. The request word and the snapshot cell on their own.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "loop/control_channel.hpp"
#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

constexpr std::uint8_t kVelocityMove = 28;
constexpr std::uint8_t kSetControlMode = 9;
std::uint8_t command_of(const hal::CanFrame& f) { return f.data[0] & 0x7F; }
bool to_a_board(const hal::CanFrame& f) { return (f.id & 0x700) == 0; }

TEST(ControlRequest, PacksIntoOneWordAndBack) {
  const loop::ControlRequest r{false, est::Source::fused, 1234, 0xDEADBEEF, 65535};
  const auto back = loop::ControlRequest::unpack(r.pack());
  EXPECT_EQ(back.enabled, false);
  EXPECT_EQ(back.source, est::Source::fused);
  EXPECT_EQ(back.holds, 1234u);
  EXPECT_EQ(back.sequence, 0xDEADBEEFu);
  EXPECT_EQ(back.depth_mm, 65535u);
  EXPECT_EQ(loop::ControlRequest::unpack(loop::ControlRequest{true, est::Source::kff, 4096 + 7, 1, 940}.pack()).holds, 7u);
}

struct Trivial {
  std::uint64_t a = 0;
  std::uint64_t b = 0;
  std::uint8_t c = 0;
};

TEST(SnapshotCell, AReaderNeverSeesATornValue) {
  loop::SnapshotCell<Trivial> cell;
  Trivial out;
  EXPECT_FALSE(cell.read(out));  // nothing published yet
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= 200000; ++i) cell.publish({i, ~i, static_cast<std::uint8_t>(i)});
    done.store(true);
  });
  std::uint64_t reads = 0, torn = 0, last = 0, backwards = 0;
  while (!done.load()) {
    if (!cell.read(out)) continue;
    ++reads;
    torn += out.b != ~out.a || out.c != static_cast<std::uint8_t>(out.a);
    backwards += out.a < last;
    last = out.a;
  }
  writer.join();
  ASSERT_TRUE(cell.read(out));
  EXPECT_EQ(out.a, 200000u);
  EXPECT_EQ(torn, 0u) << "of " << reads;
  EXPECT_EQ(backwards, 0u);
}

struct Rig {
  explicit Rig(sim::TorsoScript torso = early_torso_motion()) : script(torso) {}
  app::Settings s = kff_settings();
  sim::TorsoScript script;
  sim::LockstepSim sim{s.robot, s.controller, app::to_sim_params(s, 0), 2, script};
  FaultyTransport faulty{sim.transport()};
  loop::ControlChannel channel{{true, est::Source::kff, 0, 0}};
  loop::ControlRequest wanted{true, est::Source::kff, 0, 0};

  /// One cycle as the daemon runs it: the requests, the cycle, the snapshot.
  const loop::CycleReport& step() {
    channel.apply(sim.controller());
    const auto& r = sim.step(faulty);
    channel.publish(sim.controller());
    return r;
  }
  loop::ControlState state() {
    loop::ControlState st;
    EXPECT_TRUE(channel.state(st));
    return st;
  }
  bool stabilizing() { return sim.controller().report().safe == loop::SafeReason::none; }
  icub_can::ControlMode mode(int head_joint) const {
    return sim.head().boards().mode(static_cast<Joint>(kNumTorsoJoints + head_joint));
  }
};

TEST(ControlChannel, DisableParksTheHeadAndEnableRunsTheEnableSequenceAgain) {
  Rig rig;
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.stabilizing());
  int velocity_moves = 0, zero_moves = 0, position_modes = 0, frames = 0;
  rig.faulty.on_send = [&](const hal::CanFrame& f) {
    if (!to_a_board(f)) return;
    ++frames;
    if (command_of(f) == kVelocityMove) {
      ++velocity_moves;
      zero_moves += f.data[1] == 0 && f.data[2] == 0;
    }
    position_modes += command_of(f) == kSetControlMode && f.dlc == 2 &&
                      f.data[1] == static_cast<std::uint8_t>(icub_can::ControlMode::position);
  };

  rig.wanted.enabled = false;
  const auto sequence = rig.channel.post(rig.wanted);
  const auto& first = rig.step();
  EXPECT_EQ(first.safe, loop::SafeReason::disabled);
  for (const float v : first.cmd_deg_s) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(velocity_moves, kNumHeadJoints);  // zero to every head joint at once
  EXPECT_EQ(zero_moves, kNumHeadJoints);
  auto st = rig.state();
  EXPECT_FALSE(st.enabled);
  EXPECT_EQ(st.applied_sequence, sequence);

  for (int i = 0; i < kNumHeadJoints + 2; ++i) rig.step();  // one position mode per setup slot
  EXPECT_EQ(position_modes, kNumHeadJoints);
  for (int j = 0; j < kNumHeadJoints; ++j) EXPECT_EQ(rig.mode(j), icub_can::ControlMode::position) << j;

  // Parked: nothing more to the boards, their position mode is no reset to us, the bus is read.
  frames = 0;
  const auto retries = rig.sim.controller().counters().io.board_retries;
  for (int i = 0; i < 100; ++i) {
    const auto& r = rig.step();
    EXPECT_EQ(r.safe, loop::SafeReason::disabled);
    EXPECT_GT(r.can_frames, 0u);
  }
  EXPECT_EQ(frames, 0);
  EXPECT_EQ(rig.sim.controller().counters().io.board_retries, retries);
  EXPECT_TRUE(rig.state().report.phase == loop::Phase::running);

  rig.wanted.enabled = true;
  rig.channel.post(rig.wanted);
  int cycles = 0;
  while (!rig.stabilizing() && cycles < 100) {
    rig.step();
    ++cycles;
  }
  EXPECT_TRUE(rig.stabilizing()) << loop::to_string(rig.sim.controller().report().safe);
  EXPECT_TRUE(rig.state().enabled);
  for (int j = 0; j < kNumHeadJoints; ++j) EXPECT_EQ(rig.mode(j), icub_can::ControlMode::velocity) << j;
  EXPECT_EQ(rig.sim.controller().counters().io.board_retries, retries + kNumHeadJoints);
  rig.step();
  EXPECT_NE(rig.sim.controller().report().cmd_deg_s[2], 0.0f);  // the neck follows the torso again
}

TEST(ControlChannel, HoldCapturesTheFixationPointOfNow) {
  Rig rig;
  rig.sim.run_until(2.5);
  ASSERT_TRUE(rig.stabilizing());
  const auto& c = rig.sim.controller();
  ASSERT_TRUE(c.stabilizer().has_reference());
  const Eigen::Vector3d before = c.stabilizer().reference();
  ASSERT_GT((before - c.kinematics().x_fp).norm(), 1e-5);  // the torso moved it a little
  ++rig.wanted.holds;
  rig.channel.post(rig.wanted);
  rig.step();
  const Eigen::Vector3d after = c.stabilizer().reference();
  EXPECT_GT((after - before).norm(), 1e-5);
  EXPECT_LT((after - c.kinematics().x_fp).norm(), (before - c.kinematics().x_fp).norm());
  const auto st = rig.state();
  EXPECT_TRUE(st.has_reference);
  EXPECT_NEAR(st.reference[0], after(0), 1e-6);
}

TEST(ControlChannel, ADepthRequestChangesTheEyeCommandsFromTheNextCycle) {
  Rig rig;
  rig.sim.run_until(2.5);
  ASSERT_TRUE(rig.stabilizing());
  const auto& c = rig.sim.controller();
  EXPECT_EQ(c.stabilizer().depth(), 0.0);
  rig.wanted.depth_mm = 3000;  // 3 m: far beyond the fixation point, the eyes turn less
  rig.channel.post(rig.wanted);
  rig.step();
  EXPECT_DOUBLE_EQ(c.stabilizer().depth(), 3.0);
  EXPECT_FLOAT_EQ(rig.state().depth_m, 3.0F);
  rig.wanted.depth_mm = 0;
  rig.channel.post(rig.wanted);
  rig.step();
  EXPECT_EQ(c.stabilizer().depth(), 0.0);
  EXPECT_EQ(rig.state().depth_m, 0.0F);
}

TEST(ControlChannel, ASourceSwitchTakesEffectAtTheNextCycle) {
  Rig rig(sim::TorsoScript{});  // a still torso: the gyro bias is calibrated at rest, as at start
  rig.sim.run_until(1.5);
  ASSERT_TRUE(rig.stabilizing());

  // kFF at start configured no IMU: iFB configures it and calibrates the bias first.
  rig.wanted.source = est::Source::ifb;
  rig.channel.post(rig.wanted);
  const auto& r = rig.step();
  EXPECT_EQ(r.configured, est::Source::ifb);
  EXPECT_EQ(rig.state().configured, est::Source::ifb);
  EXPECT_EQ(r.phase, loop::Phase::configuring_imu);
  EXPECT_EQ(r.safe, loop::SafeReason::starting);
  const double t = rig.sim.time_s();
  while (!rig.stabilizing() && rig.sim.time_s() < t + 10.0) rig.step();
  EXPECT_TRUE(rig.stabilizing()) << loop::to_string(rig.sim.controller().phase());
  EXPECT_EQ(rig.sim.controller().report().source, est::Source::ifb);

  rig.wanted.source = est::Source::kff;  // back: no IMU phase, at once
  rig.channel.post(rig.wanted);
  rig.step();
  rig.step();
  EXPECT_TRUE(rig.stabilizing());
  EXPECT_EQ(rig.state().report.source, est::Source::kff);
}

}  // namespace
}  // namespace gazestab::test
