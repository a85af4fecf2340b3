#include "cycle_replay.hpp"

#include "sim/lockstep.hpp"

namespace gazestab::bench {
namespace {

/// Passes everything through to the simulated head and keeps what it received.
class RecordingTransport final : public loop::Transport {
 public:
  RecordingTransport(loop::Transport& inner, Recording& out) : inner_(inner), out_(out) {}

  hal::IoResult can_send(const hal::CanFrame& frame) noexcept override {
    return inner_.can_send(frame);
  }
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    const auto batch = inner_.can_receive_batch(out);
    out_.frames.insert(out_.frames.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(batch.count));
    return batch;
  }
  const hal::CanBusStatus& can_status() const noexcept override {
    out_.can_status = inner_.can_status();
    return inner_.can_status();
  }
  std::ptrdiff_t imu_read(std::span<std::uint8_t> buffer, std::int64_t& rx_time_ns) noexcept override {
    const auto n = inner_.imu_read(buffer, rx_time_ns);
    if (n > 0) {
      const std::size_t begin = out_.bytes.size();
      out_.bytes.insert(out_.bytes.end(), buffer.begin(), buffer.begin() + n);
      out_.chunks.push_back({begin, out_.bytes.size(), rx_time_ns});
    }
    return n;
  }
  bool imu_write(std::span<const std::uint8_t> bytes) noexcept override {
    return inner_.imu_write(bytes);
  }
  ImuLink imu_link() const noexcept override { return inner_.imu_link(); }
  void advance_to(std::int64_t t_ns) noexcept override {
    inner_.advance_to(t_ns);
    out_.cycles.push_back({t_ns, out_.frames.size(), out_.frames.size(), out_.chunks.size(),
                           out_.chunks.size()});
  }
  /// Closes the cycle advance_to() opened.
  void end_cycle() {
    out_.cycles.back().frames_end = out_.frames.size();
    out_.cycles.back().chunks_end = out_.chunks.size();
  }

 private:
  loop::Transport& inner_;
  Recording& out_;
};

bool same_command(const loop::CycleReport& a, const loop::CycleReport& b) {
  return a.cmd_deg_s == b.cmd_deg_s && a.safe == b.safe && a.commands_sent == b.commands_sent;
}

}  // namespace

CycleReplay::CycleReplay(double warmup_s, std::size_t cycles)
    : settings_(app::load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml")) {
  sim::TorsoScript script;
  script.self_motion = true;
  sim::LockstepSim sim(settings_.robot, settings_.controller, app::to_sim_params(settings_, 0), 1,
                       script);
  sim.run_until(warmup_s);
  start_.emplace(sim.controller());
  RecordingTransport recorder(sim.transport(), recording_);
  std::vector<loop::CycleReport> recorded;
  recorded.reserve(cycles);
  for (std::size_t i = 0; i < cycles; ++i) {
    recorded.push_back(sim.step(recorder));
    recorder.end_cycle();
    if (recorded.back().safe == loop::SafeReason::none) ++stabilizing_;
  }
  restart();
  matches_ = true;
  for (std::size_t i = 0; i < cycles; ++i) matches_ = matches_ && same_command(cycle(), recorded[i]);
  restart();
}

const loop::CycleReport& CycleReplay::cycle() noexcept {
  const std::size_t i = next_++;
  ++replayed_;
  transport_.select(i);
  return controller_->cycle(transport_, recording_.cycles[i].t_ns);
}

}  // namespace gazestab::bench
