// One controller cycle alone, on recorded inputs: the CAN frames and MTx bytes the simulated
// head delivered over a window of a stabilizing run, replayed from memory into a copy of the
// controller taken at the window's start (so every replayed cycle is one the recording ran,
// bit for bit), with no plant behind the transport.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "app/settings.hpp"
#include "loop/controller.hpp"
#include "loop/transport.hpp"

namespace gazestab::bench {

/// What a transport delivered, cycle by cycle.
struct Recording {
  struct ImuChunk {
    std::size_t begin = 0, end = 0;  ///< into bytes
    std::int64_t rx_time_ns = 0;
  };
  struct Cycle {
    std::int64_t t_ns = 0;
    std::size_t frames_begin = 0, frames_end = 0;  ///< into frames
    std::size_t chunks_begin = 0, chunks_end = 0;  ///< into chunks
  };
  std::vector<hal::CanFrame> frames;
  std::vector<std::uint8_t> bytes;
  std::vector<ImuChunk> chunks;
  std::vector<Cycle> cycles;
  hal::CanBusStatus can_status{};
};

/// Plays one recorded cycle per advance_to(); sends go nowhere.
class ReplayTransport final : public loop::Transport {
 public:
  explicit ReplayTransport(const Recording& recording) noexcept : r_(recording) {}

  /// Selects cycle `i` of the recording (advance_to is the simulated plant's hook; here the
  /// cycle index is what moves).
  void select(std::size_t i) noexcept {
    const auto& c = r_.cycles[i];
    frame_ = c.frames_begin;
    frames_end_ = c.frames_end;
    chunk_ = c.chunks_begin;
    chunks_end_ = c.chunks_end;
  }
  hal::IoResult can_send(const hal::CanFrame&) noexcept override { return hal::IoResult::ok; }
  loop::CanBatch can_send_batch(std::span<const hal::CanFrame> frames) noexcept override {
    return {frames.size(), hal::IoResult::ok};
  }
  loop::CanBatch can_receive_batch(std::span<hal::CanFrame> out) noexcept override {
    const std::size_t n = std::min(out.size(), frames_end_ - frame_);
    std::copy_n(r_.frames.begin() + static_cast<std::ptrdiff_t>(frame_), n, out.begin());
    frame_ += n;
    return {n, n == out.size() ? hal::IoResult::ok : hal::IoResult::nothing};
  }
  const hal::CanBusStatus& can_status() const noexcept override { return r_.can_status; }
  std::ptrdiff_t imu_read(std::span<std::uint8_t> out, std::int64_t& rx_time_ns) noexcept override {
    if (chunk_ == chunks_end_) return 0;
    const auto& c = r_.chunks[chunk_++];
    const std::size_t n = c.end - c.begin;  // recorded reads were at most out.size()
    std::copy(r_.bytes.begin() + static_cast<std::ptrdiff_t>(c.begin),
              r_.bytes.begin() + static_cast<std::ptrdiff_t>(c.end), out.begin());
    rx_time_ns = c.rx_time_ns;
    return static_cast<std::ptrdiff_t>(n);
  }
  bool imu_write(std::span<const std::uint8_t>) noexcept override { return true; }

 private:
  const Recording& r_;
  std::size_t frame_ = 0, frames_end_ = 0, chunk_ = 0, chunks_end_ = 0;
};

/// The stabilizing fused neck+eyes controller of config/sim.toml (Experiment A's torso motion),
/// run in lockstep with the simulated head to `warmup_s`, then recorded for `cycles` cycles.
class CycleReplay {
 public:
  CycleReplay(double warmup_s, std::size_t cycles);

  /// One recorded cycle through the controller; after the last, the controller is restored to
  /// the window's start (not real-time: a copy; call it outside what is timed).
  const loop::CycleReport& cycle() noexcept;
  bool at_window_end() const noexcept { return next_ == recording_.cycles.size(); }
  void restart() {
    controller_.emplace(*start_);
    next_ = 0;
  }

  std::size_t cycles() const noexcept { return recording_.cycles.size(); }
  /// Calls of cycle() so far, the construction's check included.
  std::uint64_t replayed() const noexcept { return replayed_; }
  /// Cycles of the recording that were stabilizing (no safe reason).
  std::size_t stabilizing_cycles() const noexcept { return stabilizing_; }
  /// Replayed commands equal to the recorded ones (checked over one pass at construction).
  bool replay_matches() const noexcept { return matches_; }
  const loop::GazeController& controller() const noexcept { return *controller_; }

 private:
  app::Settings settings_;  ///< the controllers keep a reference to its robot
  Recording recording_;
  std::optional<loop::GazeController> start_;  ///< the controller at the window's start
  std::optional<loop::GazeController> controller_;
  ReplayTransport transport_{recording_};
  std::size_t next_ = 0;
  std::uint64_t replayed_ = 0;
  std::size_t stabilizing_ = 0;
  bool matches_ = false;
};

}  // namespace gazestab::bench
