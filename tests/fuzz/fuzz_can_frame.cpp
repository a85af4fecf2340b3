// libFuzzer: arbitrary CAN frames (any 11-bit id, dlc 0..8, any data: the transport's contract)
// through the iCub codec's decoders, loop::FrameDecoder, and HeadIo::read/write with the boards'
// lifecycles on iCub v2's joint map, cycle by cycle (10 ms). Checks: no memory error or UB,
// nothing allocates on the way (EIGEN_RUNTIME_NO_MALLOC aborts), HeadIo's outputs stay finite.
//
// Input: 12-byte records, read front to back (tests/fuzz/can_frame/ seeds are candump lines
// turned into records by tests/fuzz/can_frame/README):
//   byte 0: bit 0 the cycle ends after this frame, bit 1 the frame has no receive time,
//           bit 2 the sends of this cycle fail, bit 3 the bus is off, bits 4-7 the frame's age
//           in ms; bytes 1-2: id (little endian, masked to 11 bits); byte 3: dlc (mod 9);
//   bytes 4-11: data.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "config/robot_loader.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "loop/head_io.hpp"
#include "loop/joint_feedback.hpp"

using namespace gazestab;

namespace {

constexpr std::int64_t kPeriodNs = 10'000'000;
constexpr std::size_t kRecord = 12;

/// Hands read() the frames of the input's current cycle.
class FuzzTransport final : public loop::Transport {
 public:
  explicit FuzzTransport(std::span<const std::uint8_t> input) : input_(input) {}
  bool done() const { return input_.size() < kRecord; }
  void start_cycle(std::int64_t now_ns) {
    now_ns_ = now_ns;
    cycle_ended_ = false;
    if (!done()) {
      sends_fail_ = (input_[0] & 0x04) != 0;
      status_.bus_off = (input_[0] & 0x08) != 0;
    }
  }
  hal::IoResult can_send(const hal::CanFrame&) noexcept override {
    return sends_fail_ ? hal::IoResult::error : hal::IoResult::ok;
  }
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    return loop::each_frame(out, [this](hal::CanFrame& f) { return receive_one(f); });
  }
  const hal::CanBusStatus& can_status() const noexcept override { return status_; }
  std::ptrdiff_t imu_read(std::span<std::uint8_t>, std::int64_t&) noexcept override { return 0; }
  bool imu_write(std::span<const std::uint8_t>) noexcept override { return true; }

 private:
  hal::IoResult receive_one(hal::CanFrame& frame) noexcept {
    if (cycle_ended_ || done()) return hal::IoResult::nothing;
    const std::uint8_t control = input_[0];
    frame.id = (input_[1] | static_cast<std::uint32_t>(input_[2]) << 8) & 0x7FFU;
    frame.dlc = static_cast<std::uint8_t>(input_[3] % 9);
    for (std::size_t k = 0; k < frame.data.size(); ++k) frame.data[k] = input_[4 + k];
    frame.rx_time_ns = (control & 0x02) != 0 ? 0 : now_ns_ - (control >> 4) * 1'000'000LL;
    cycle_ended_ = (control & 0x01) != 0;
    input_ = input_.subspan(kRecord);
    (void)icub_can::decode_polling(frame);
    (void)icub_can::decode_position(frame);
    (void)icub_can::decode_status(frame);
    (void)icub_can::decode_firmware_version_reply(frame);
    return hal::IoResult::ok;
  }

  std::span<const std::uint8_t> input_;
  std::int64_t now_ns_ = 0;
  bool cycle_ended_ = false;
  bool sends_fail_ = false;
  hal::CanBusStatus status_;
};

const RobotDescription& robot() {
  static const RobotDescription r =
      load_robot_description(GAZESTAB_SOURCE_DIR "/config/robots/icub-v2.toml");
  return r;
}

void check(const loop::HeadState& s) {
  for (const double q : s.joints.q_deg) {
    if (!std::isfinite(q)) std::abort();
  }
  if (!s.w_S.allFinite() || !s.neck_sent_rad_s.allFinite()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  loop::HeadIoParams params;
  params.configure_imu = false;
  loop::HeadIo io(robot(), params);
  const JointMap map(robot());
  const loop::FrameDecoder frames(map);
  loop::JointFeedback direct;
  loop::EncoderPlausibility encoders(robot(), params.encoders);
  FuzzTransport transport({data, size});
  loop::HeadCommand command;
  command.q_N_dot = Eigen::Vector3d(0.1, -0.2, 0.3);
  command.q_E_dot = Eigen::Vector3d(-0.3, 0.2, 0.1);
  std::int64_t now_ns = 1'000'000'000;
  while (!transport.done()) {
    transport.start_cycle(now_ns);
    check(io.read(transport, now_ns));
    (void)io.write(transport, command, now_ns);
    hal::CanFrame frame;
    transport.start_cycle(now_ns);
    if (transport.can_receive(frame) == hal::IoResult::ok) frames.apply(frame, now_ns, encoders, direct);
    now_ns += kPeriodNs;
  }
  while (io.shutdown_step(transport)) {
  }
  return 0;
}
