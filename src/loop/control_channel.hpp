// The control socket's way into the loop and the loop's state out of it, without a lock: the
// server thread posts the wanted state (enabled, source, hold count, depth) as one atomic word; the
// control thread reads it at the start of a cycle, applies what changed, and publishes a
// snapshot of its state at the end (SnapshotCell). Neither side waits for the other; nothing
// here allocates.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "loop/controller.hpp"
#include "loop/snapshot_cell.hpp"

namespace gazestab::loop {

/// What the operator wants, whole (a later request replaces an earlier one).
struct ControlRequest {
  bool enabled = true;
  est::Source source = est::Source::none;
  std::uint32_t holds = 0;     ///< fixation-point captures asked (wraps at 2^12)
  std::uint32_t sequence = 0;  ///< one more per post: the loop reports the last it applied
  std::uint16_t depth_mm = 0;  ///< stabilization depth, mm; 0 = the fixation point

  std::uint64_t pack() const noexcept;
  static ControlRequest unpack(std::uint64_t word) noexcept;
  /// A depth in m as depth_mm (rounded; <= 0 or non-finite: 0, the fixation point).
  static std::uint16_t depth_in_mm(double depth_m) noexcept;
};

/// The loop's state as the server reads it (trivially copyable).
struct ControlState {
  CycleReport report{};
  ControllerCounters counters{};
  bool enabled = true;
  est::Source configured = est::Source::none;  ///< the source asked for (report.source: in use)
  bool fallback = false;                       ///< in use != asked (IMU stale, stability guard)
  std::uint32_t fallback_changes = 0;
  bool has_reference = false;                  ///< the fixation point the hold pulls back to
  std::array<float, 3> reference{};
  float depth_m = 0.0F;                        ///< stabilization depth; 0 = the fixation point
  std::uint32_t applied_sequence = 0;          ///< the last request the loop applied
};

class ControlChannel {
 public:
  /// The loop starts as `initial` says (sequence 0: nothing posted yet).
  explicit ControlChannel(const ControlRequest& initial) noexcept
      : request_(initial.pack()), applied_(initial) {}

  /// Server side: replaces the wanted state; returns its sequence number.
  std::uint32_t post(ControlRequest request) noexcept;
  ControlRequest wanted() const noexcept { return ControlRequest::unpack(request_.load(std::memory_order_acquire)); }
  /// Any thread: the loop's latest snapshot; false before its first cycle.
  bool state(ControlState& out) const noexcept { return state_.read(out); }

  /// Control thread, at the start of a cycle: applies to `controller` what changed since the
  /// last call. Real-time safe.
  void apply(GazeController& controller) noexcept;
  /// Control thread, after the cycle. Real-time safe.
  void publish(const GazeController& controller) noexcept;

 private:
  std::atomic<std::uint64_t> request_;
  std::uint32_t next_sequence_ = 0;   ///< server thread only
  ControlRequest applied_;            ///< control thread only
  SnapshotCell<ControlState> state_;
};

}  // namespace gazestab::loop
