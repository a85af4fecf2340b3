// One head axis' way from power-on to streaming velocity references, as a small state machine:
//
//   enabling ──(SET_CONTROL_MODE velocity sent)──> confirming ──(fresh velocity report)──> streaming
//      ^                                              │ no velocity report within           │
//      │                                              │ confirm_timeout_ns                  │ another mode reported
//      └──────────── retry (bounded) <────────────────┴─────────────────────────────────────┘ or silent
//                                                                                             while the others talk
//   retry with max_retries already spent in this episode ──> failed (terminal: the head stays safe)
//
// enabling sends the sequence GET_FIRMWARE_VERSION (the protocol handshake a rebooted board
// needs before it leaves idle), SET_VEL_SHIFT, SET_VEL_TIMEOUT, SET_CONTROL_MODE(velocity), one
// frame at a time as the caller grants slots (the boards lose frames sent back to back). In
// confirming, a GET_CONTROL_MODE is asked once mode_query_delay_ns after the SET_CONTROL_MODE,
// in case the STATUS broadcast that reports the change is lost. Reaching streaming refills the
// retry budget. A board in hwFault is not re-enabled (it accepts only forceIdle, a person's
// decision); it stays where it is and the controller reports the fault.
// Pure: no I/O, no clock (time is passed in), no heap. Real-time safe.
#pragma once

#include <array>
#include <cstdint>

#include "loop/stamp.hpp"

namespace gazestab::loop {

/// What the bus said about one axis (receive times of the frames, monotonic ns).
struct AxisObservation {
  std::uint8_t mode = 0;               ///< latest control-mode byte (STATUS or GET_CONTROL_MODE reply)
  std::int64_t mode_stamp_ns = kNever;  ///< when that report arrived
  std::int64_t heard_ns = kNever;       ///< when any frame of the axis last arrived (position or mode)
  std::int64_t head_heard_ns = kNever;  ///< when any frame of any head axis last arrived
};

struct BoardLifecycleParams {
  /// Re-sent enable sequences per episode before the axis is given up. 5 retries of ~0.3 s each:
  /// a board that rebooted or lost one frame is back within a second, a dead one is reported
  /// within ~2 s.
  int max_retries = 5;
  /// GET_CONTROL_MODE this long after SET_CONTROL_MODE if no report came: a STATUS broadcast
  /// follows a mode change within one broadcast period (5 ms), so 50 ms means it was lost.
  std::int64_t mode_query_delay_ns = 50'000'000;
  /// No velocity report this long after SET_CONTROL_MODE: the frame (or the board) was lost;
  /// re-send. Leaves room for the query and its answer (a few cycles).
  std::int64_t confirm_timeout_ns = 250'000'000;
  /// A streaming axis is re-enabled when the other head boards were heard this long after its
  /// last frame (POSITION comes every 5 ms). Measured against the other boards, not the loop's
  /// clock: a stalled loop or an unplugged bus silences every board at once, and re-enabling
  /// cannot help there (the encoders are stale, the head is safe anyway).
  std::int64_t silent_timeout_ns = 250'000'000;
};

class BoardLifecycle {
 public:
  enum class State : std::uint8_t { enabling, confirming, streaming, failed };
  enum class Frame : std::uint8_t {
    none, firmware_version, vel_shift, vel_timeout, control_mode_velocity, get_control_mode,
  };
  /// The enable sequence, in order.
  static constexpr std::array<Frame, 4> kEnableSequence{
      Frame::firmware_version, Frame::vel_shift, Frame::vel_timeout, Frame::control_mode_velocity};

  explicit BoardLifecycle(const BoardLifecycleParams& params = {}) noexcept : params_(params) {}

  /// Takes in what the bus said; at most one transition per call.
  void update(const AxisObservation& obs, std::int64_t now_ns) noexcept;
  /// The setup frame this axis wants sent now (none if nothing is due).
  Frame pending(std::int64_t now_ns) const noexcept;
  /// The frame pending() returned went out at `now_ns`. A refused send is not reported: the frame
  /// stays pending for the next slot.
  void sent(Frame frame, std::int64_t now_ns) noexcept;

  State state() const noexcept { return state_; }
  bool streaming() const noexcept { return state_ == State::streaming; }
  bool failed() const noexcept { return state_ == State::failed; }
  /// Re-sent enable sequences since construction (every episode).
  std::uint32_t retries() const noexcept { return retries_; }
  /// Retries spent in the current episode (0 once streaming).
  int episode_retries() const noexcept { return episode_retries_; }

 private:
  void retry() noexcept;

  BoardLifecycleParams params_;
  State state_ = State::enabling;
  std::uint8_t next_ = 0;                  ///< index into kEnableSequence while enabling
  std::int64_t set_mode_sent_ns_ = kNever;  ///< when SET_CONTROL_MODE(velocity) went out
  bool queried_ = false;                   ///< GET_CONTROL_MODE asked in this attempt
  std::int64_t confirmed_stamp_ns_ = kNever;  ///< the report that confirmed velocity mode
  int episode_retries_ = 0;
  std::uint32_t retries_ = 0;
};

const char* to_string(BoardLifecycle::State state) noexcept;

}  // namespace gazestab::loop
