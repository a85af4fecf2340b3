// The batched CAN receive: the loop drains the bus with one can_receive_batch() a cycle, at most
// kMaxFramesPerCycle frames, counting a failed receive as before and keeping each frame's receive
// time; the simulated transport and the per-frame adapter (each_frame) fill a batch in order.
// The batched send: a cycle's VELOCITY_MOVE frames in one can_send_batch(), each tried and
// counted as six can_send() calls would be.
#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "config/robot_loader.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "loop/head_io.hpp"
#include "robot/joint_map.hpp"
#include "sim/sim_transport.hpp"
#include "app/settings.hpp"

namespace gazestab::test {
namespace {

constexpr std::int64_t kNow = 1'000'000'000;
constexpr auto kMaxFrames = static_cast<std::size_t>(loop::HeadIo::kMaxFramesPerCycle);

const RobotDescription& robot() {
  static const RobotDescription r =
      load_robot_description(GAZESTAB_SOURCE_DIR "/config/robots/icub-v2.toml");
  return r;
}

/// A queue of frames, each receive taking one; `fail_before` queued frames ahead of a failed
/// receive (negative: none). Counts its batch calls. Its sends are tried in `tried`, the k-th
/// answered with send_results[k] (ok past its end); batches by the default can_send_batch().
class QueueTransport final : public loop::Transport {
 public:
  std::deque<hal::CanFrame> queue;
  int fail_before = -1;
  int batches = 0;
  std::vector<hal::IoResult> send_results;
  std::vector<hal::CanFrame> tried;
  int send_batches = 0;

  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    ++batches;
    return loop::each_frame(out, [this](hal::CanFrame& f) {
      if (fail_before == 0) {
        fail_before = -1;
        return hal::IoResult::error;
      }
      if (queue.empty()) return hal::IoResult::nothing;
      if (fail_before > 0) --fail_before;
      f = queue.front();
      queue.pop_front();
      return hal::IoResult::ok;
    });
  }
  hal::IoResult can_send(const hal::CanFrame& f) noexcept override {
    tried.push_back(f);
    return tried.size() <= send_results.size() ? send_results[tried.size() - 1] : hal::IoResult::ok;
  }
  loop::CanBatch can_send_batch(std::span<const hal::CanFrame> frames) noexcept override {
    ++send_batches;
    return Transport::can_send_batch(frames);
  }
  const hal::CanBusStatus& can_status() const noexcept override { return status_; }
  std::ptrdiff_t imu_read(std::span<std::uint8_t>, std::int64_t&) noexcept override { return 0; }
  bool imu_write(std::span<const std::uint8_t>) noexcept override { return true; }

 private:
  hal::CanBusStatus status_{};
};

/// The neck pitch's POSITION broadcast (2048 ticks: 0 deg), received at `rx_ns`.
hal::CanFrame neck_position(std::int64_t rx_ns) {
  auto f = icub_can::encode_position({JointMap(robot()).address_of(Joint::neck_pitch).address, {2048, 2048}});
  f.rx_time_ns = rx_ns;
  return f;
}

struct Rig {
  loop::HeadIoParams params = [] {
    loop::HeadIoParams p;
    p.configure_imu = false;
    return p;
  }();
  loop::HeadIo io{robot(), params};
  QueueTransport bus;

  /// Queues `n` broadcasts, the k-th received at kNow - n + k (the last one newest).
  void queue(std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      bus.queue.push_back(neck_position(kNow - static_cast<std::int64_t>(n - k)));
    }
  }
  const loop::HeadState& read() { return io.read(bus, kNow); }
  std::int64_t neck_pitch_rx_ns() const {
    return io.state().joints.position_rx_ns[static_cast<std::size_t>(index(Joint::neck_pitch))];
  }
};

TEST(CanBatch, AnEmptyBusIsNoFrameAndNoError) {
  Rig rig;
  EXPECT_EQ(rig.read().can_frames, 0U);
  EXPECT_EQ(rig.bus.batches, 1);
  EXPECT_EQ(rig.io.counters().can_rx_errors, 0U);
  EXPECT_EQ(rig.neck_pitch_rx_ns(), loop::kNever);
}

TEST(CanBatch, TheQueueIsDrainedInOneCallInArrivalOrder) {
  Rig rig;
  rig.queue(22);
  EXPECT_EQ(rig.read().can_frames, 22U);
  EXPECT_EQ(rig.bus.batches, 1);
  EXPECT_TRUE(rig.bus.queue.empty());
  EXPECT_EQ(rig.neck_pitch_rx_ns(), kNow - 1);  // the newest frame was applied last
  EXPECT_EQ(rig.io.counters().can_rx_errors, 0U);
  EXPECT_EQ(rig.io.counters().can_rx_unstamped, 0U);
}

TEST(CanBatch, AQueueLongerThanACycleIsReadOverTwoCycles) {
  Rig rig;
  rig.queue(kMaxFrames + 10);
  EXPECT_EQ(rig.read().can_frames, kMaxFrames);
  EXPECT_EQ(rig.bus.queue.size(), 10U);
  EXPECT_EQ(rig.neck_pitch_rx_ns(), kNow - 11);  // the 256th of 266
  EXPECT_EQ(rig.read().can_frames, 10U);
  EXPECT_TRUE(rig.bus.queue.empty());
  EXPECT_EQ(rig.bus.batches, 2);
  EXPECT_EQ(rig.io.counters().can_rx_errors, 0U);
}

TEST(CanBatch, AFailedReceiveMidBatchKeepsTheFramesBeforeItAndIsCountedOnce) {
  Rig rig;
  rig.queue(8);
  rig.bus.fail_before = 5;
  EXPECT_EQ(rig.read().can_frames, 5U);
  EXPECT_EQ(rig.io.counters().can_rx_errors, 1U);
  EXPECT_EQ(rig.neck_pitch_rx_ns(), kNow - 4);  // the fifth of eight
  EXPECT_EQ(rig.read().can_frames, 3U);          // the rest the next cycle
  EXPECT_EQ(rig.io.counters().can_rx_errors, 1U);
  EXPECT_EQ(rig.neck_pitch_rx_ns(), kNow - 1);
}

TEST(CanBatch, AFailureBeforeAnyFrameIsCounted) {
  Rig rig;
  rig.queue(3);
  rig.bus.fail_before = 0;
  EXPECT_EQ(rig.read().can_frames, 0U);
  EXPECT_EQ(rig.io.counters().can_rx_errors, 1U);
  EXPECT_EQ(rig.read().can_frames, 3U);
}

TEST(CanBatch, AnUnstampedFrameIsReadAtTheCycleTimeAndCounted) {
  Rig rig;
  rig.bus.queue.push_back(neck_position(0));
  EXPECT_EQ(rig.read().can_frames, 1U);
  EXPECT_EQ(rig.io.counters().can_rx_unstamped, 1U);
  EXPECT_EQ(rig.neck_pitch_rx_ns(), kNow);
}

TEST(CanBatch, ReceiveEachStopsAtAFullSpanWithoutAskingAgain) {
  QueueTransport bus;
  for (int k = 0; k < 4; ++k) bus.queue.push_back(neck_position(k + 1));
  std::array<hal::CanFrame, 3> out{};
  const auto batch = bus.can_receive_batch(out);
  EXPECT_EQ(batch.count, 3U);
  EXPECT_EQ(batch.end, hal::IoResult::ok);
  EXPECT_EQ(out[0].rx_time_ns, 1);
  EXPECT_EQ(out[2].rx_time_ns, 3);
  EXPECT_EQ(bus.queue.size(), 1U);
  hal::CanFrame f;
  EXPECT_EQ(bus.can_receive(f), hal::IoResult::ok);  // a batch of one
  EXPECT_EQ(f.rx_time_ns, 4);
  EXPECT_EQ(bus.can_receive(f), hal::IoResult::nothing);
  bus.fail_before = 0;
  EXPECT_EQ(bus.can_receive(f), hal::IoResult::error);
}

/// The simulated head's frames, received one by one, and the same run's frames in batches of
/// `size`: the same frames in the same order, stamped alike.
std::vector<hal::CanFrame> sim_frames(std::size_t size, int cycles) {
  const auto s = app::load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml");
  sim::TorsoScript script;
  script.self_motion = true;
  script.start_delay_s = 0.0;  // the torso host's frames from the start, ahead of the boards'
  const auto params = app::to_sim_params(s, 0);
  sim::SimTransport sim(s.robot, params, 1, script);
  std::vector<hal::CanFrame> frames;
  std::vector<hal::CanFrame> batch(size);
  for (int c = 1; c <= cycles; ++c) {
    sim.advance_to(params.start_time_ns + c * 10'000'000LL);
    for (;;) {
      const auto got = sim.can_receive_batch(batch);
      EXPECT_EQ(got.end, got.count == size ? hal::IoResult::ok : hal::IoResult::nothing);
      frames.insert(frames.end(), batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(got.count));
      if (got.end != hal::IoResult::ok) break;
    }
  }
  return frames;
}

bool same(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.dlc == b.dlc && a.data == b.data && a.rx_time_ns == b.rx_time_ns;
}

TEST(CanBatch, TheSimulatedBusGivesTheSameFramesInAnyBatchSize) {
  const auto one = sim_frames(1, 30);
  ASSERT_GT(one.size(), 30U * 10U);
  for (const std::size_t size : {3U, 7U, 256U}) {
    const auto batched = sim_frames(size, 30);
    ASSERT_EQ(batched.size(), one.size()) << size;
    for (std::size_t k = 0; k < one.size(); ++k) ASSERT_TRUE(same(batched[k], one[k])) << size << " " << k;
  }
}

bool same_bytes(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.dlc == b.dlc && a.data == b.data;
}

/// One write() of distinct references to every head joint (boards still handshaking: the
/// VELOCITY_MOVE frames, then one setup frame), the sends answered with `results`.
QueueTransport write_references(const std::vector<hal::IoResult>& results,
                                loop::HeadIoCounters& counters) {
  Rig rig;
  rig.bus.send_results = results;
  loop::HeadCommand command;
  command.q_N_dot << 0.1, -0.2, 0.3;
  command.q_E_dot << -0.4, 0.5, -0.6;
  rig.io.write(rig.bus, command, kNow);
  counters = rig.io.counters();
  return rig.bus;
}

TEST(CanBatch, TheDefaultBatchSendStopsAtTheFirstRefusedFrame) {
  QueueTransport bus;
  bus.send_results = {hal::IoResult::ok, hal::IoResult::ok, hal::IoResult::nothing};
  const std::array<hal::CanFrame, 5> frames{neck_position(1), neck_position(2), neck_position(3),
                                            neck_position(4), neck_position(5)};
  const auto batch = bus.can_send_batch(frames);
  EXPECT_EQ(batch.count, 2U);
  EXPECT_EQ(batch.end, hal::IoResult::nothing);
  ASSERT_EQ(bus.tried.size(), 3U);  // the refused one tried, none after it
  EXPECT_EQ(bus.tried[2].rx_time_ns, 3);
  const auto rest = bus.can_send_batch(std::span(frames).subspan(3));
  EXPECT_EQ(rest.count, 2U);
  EXPECT_EQ(rest.end, hal::IoResult::ok);
}

TEST(CanBatch, TheReferencesAreOneBatchSentAsSixSendsWouldBe) {
  loop::HeadIoCounters clean;
  const auto all_ok = write_references({}, clean);
  EXPECT_EQ(all_ok.send_batches, 1);  // one call for the six
  ASSERT_EQ(all_ok.tried.size(), 7U);  // six references, one setup frame
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(all_ok.tried[k].data[0] & 0x7F, 28) << k;  // VELOCITY_MOVE
  }
  EXPECT_EQ(clean.can_tx_full + clean.can_tx_errors, 0U);

  // The second finds the TX queue full, the fourth fails: each counted, the ones after still sent.
  using R = hal::IoResult;
  loop::HeadIoCounters refused;
  const auto faulty = write_references({R::ok, R::nothing, R::ok, R::error, R::ok, R::ok}, refused);
  ASSERT_EQ(faulty.tried.size(), all_ok.tried.size());
  for (std::size_t k = 0; k < faulty.tried.size(); ++k) {
    EXPECT_TRUE(same_bytes(faulty.tried[k], all_ok.tried[k])) << k;  // each frame once, in order
  }
  EXPECT_EQ(faulty.send_batches, 3);  // resumed after each refused frame
  EXPECT_EQ(refused.can_tx_full, 1U);
  EXPECT_EQ(refused.can_tx_errors, 1U);
}

}  // namespace
}  // namespace gazestab::test
