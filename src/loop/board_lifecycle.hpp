// One head axis' way from power-on to streaming velocity references, as a small state machine
// that starts over whenever the board shows a sign of having reset:
//
//   handshaking ──(firmware reply)──> enabling ──(SET_CONTROL_MODE sent)──> confirming ──(fresh velocity report)──> streaming
//      ^    │ no reply within            │                                      │ no velocity report within            │
//      │    │ handshake_timeout_ns       │ a sign of a reset                    │ confirm_timeout_ns                   │ a sign of a reset
//      └────┴───── restart (bounded per episode) <───────────────────────────────┴──────────────────────────────────────┘
//   restart with max_retries already spent in this episode ──> failed
//   failed ──(back-off elapsed and the board heard since)──> handshaking (a new episode; the back-off doubles up to its bound)
//
// handshaking sends GET_FIRMWARE_VERSION and waits for its reply: a board that answers is up and
// has the protocol ack it needs to leave idle (icub-can-protocol.md §2.3). enabling then sends
// SET_VEL_SHIFT, SET_VEL_TIMEOUT, SET_BCAST_POLICY and SET_CONTROL_MODE(velocity), one frame at a
// time as the caller grants slots (the boards lose frames sent back to back). The protocol has no command that
// reads the velocity shift or the watchdog timeout back (no GET_VEL_SHIFT / GET_VEL_TIMEOUT), so
// only the mode is confirmed; the scale is checked by the motion plausibility monitor
// (motion_plausibility.hpp), which compares the joint's motion with our commands. In confirming,
// a GET_CONTROL_MODE is asked once mode_query_delay_ns after the SET_CONTROL_MODE, in case the
// STATUS broadcast that reports the change is lost. Reaching streaming refills the retry budget
// and resets the back-off.
//
// Signs of a reset (each restarts the sequence, from any state but failed): the axis' broadcasts
// stop and then come again (an update saw it silent longer than silent_timeout_ns; a stalled
// loop that then reads the queued frames at once is not a gap), or
// stay away while the other head boards talk; a mode report we did not command (to idle, position,
// ... while streaming); a firmware-version reply we did not ask for (another host handshaking
// with a rebooted board). A board in hwFault is not re-enabled (it accepts only forceIdle, a
// person's decision); it stays where it is and the controller reports the fault.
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
  std::int64_t firmware_stamp_ns = kNever;  ///< when the axis last answered GET_FIRMWARE_VERSION
};

/// Settings keys, units and ranges: [can.boards] (src/app/settings_schema.cpp).
struct BoardLifecycleParams {
  /// Restarts of the enable sequence per episode before the axis backs off. 5 retries of ~0.3 s
  /// each: a board that rebooted or lost one frame is back within a second.
  int max_retries = 5;
  /// GET_FIRMWARE_VERSION unanswered this long: the frame or the board was lost; ask again. A
  /// board answers within its next 1 ms cycle; the margin is for the loop's period and the bus.
  std::int64_t handshake_timeout_ns = 100'000'000;
  /// GET_CONTROL_MODE this long after SET_CONTROL_MODE if no report came: a STATUS broadcast
  /// follows a mode change within one broadcast period (5 ms), so 50 ms means it was lost.
  std::int64_t mode_query_delay_ns = 50'000'000;
  /// No velocity report this long after SET_CONTROL_MODE: the frame (or the board) was lost;
  /// re-send. Leaves room for the query and its answer (a few cycles).
  std::int64_t confirm_timeout_ns = 250'000'000;
  /// An axis whose frames (POSITION every 5 ms) stop this long has reset or is gone: it is
  /// re-enabled when they come again, or at once when the other head boards were heard this long
  /// after its last frame. A gap needs an update that saw the silence: frames are stamped when
  /// read, so a stalled loop reads a stall's frames late, all at once, and that is no reset.
  std::int64_t silent_timeout_ns = 250'000'000;
  /// After an episode's retries are spent, wait this long before the next episode (only if the
  /// board was heard since); doubled after each failed episode up to backoff_max_ns.
  std::int64_t backoff_ns = 1'000'000'000;
  std::int64_t backoff_max_ns = 8'000'000'000;
};

class BoardLifecycle {
 public:
  enum class State : std::uint8_t { handshaking, enabling, confirming, streaming, failed };
  enum class Frame : std::uint8_t {
    none, firmware_version, vel_shift, vel_timeout, bcast_policy, control_mode_velocity,
    get_control_mode,
  };
  /// Why the enable sequence started over (the last restart).
  enum class Restart : std::uint8_t {
    none,
    handshake_timeout,  ///< GET_FIRMWARE_VERSION unanswered
    confirm_timeout,    ///< no velocity report after SET_CONTROL_MODE
    silent,             ///< the axis silent while the other head boards talk
    broadcast_gap,      ///< the axis' broadcasts stopped and came again
    mode_changed,       ///< a mode we did not command
    firmware_reply,     ///< a firmware-version reply we did not ask for
    back_off,           ///< a new episode after a failed one
    requested,          ///< by the caller (the plausibility monitor, after a foreign commander)
  };
  static constexpr int kRestartKinds = 9;
  /// The enable sequence, in order (the first is answered before the others go out).
  /// The broadcast policy too: a reset, another host or a stray frame may have turned off the
  /// POSITION or STATUS broadcasts, and a board that stays silent is re-enabled for ever.
  static constexpr std::array<Frame, 5> kEnableSequence{Frame::firmware_version, Frame::vel_shift,
                                                        Frame::vel_timeout, Frame::bcast_policy,
                                                        Frame::control_mode_velocity};

  /// Requests unanswered this long are forgotten: a reply after that is another host's.
  static constexpr std::int64_t kLateReplyNs = 1'000'000'000;

  explicit BoardLifecycle(const BoardLifecycleParams& params = {}) noexcept
      : params_(params), backoff_ns_(params.backoff_ns) {}

  /// Takes in what the bus said; at most one transition per call.
  void update(const AxisObservation& obs, std::int64_t now_ns) noexcept;
  /// The setup frame this axis wants sent now (none if nothing is due). Inline: it is asked of
  /// every axis every cycle, and a streaming one has none.
  Frame pending(std::int64_t now_ns) const noexcept {
    if (state_ == State::handshaking) {
      return handshake_sent_ns_ == kNever ? Frame::firmware_version : Frame::none;
    }
    if (state_ == State::enabling) return kEnableSequence[next_];
    if (state_ == State::confirming && !queried_ &&
        now_ns - set_mode_sent_ns_ >= params_.mode_query_delay_ns) {
      return Frame::get_control_mode;
    }
    return Frame::none;
  }
  /// The frame pending() returned went out at `now_ns`. A refused send is not reported: the frame
  /// stays pending for the next slot.
  void sent(Frame frame, std::int64_t now_ns) noexcept;
  /// Starts the enable sequence over (a new episode: the retry budget is refilled), from any state.
  void restart(Restart why) noexcept;

  State state() const noexcept { return state_; }
  bool streaming() const noexcept { return state_ == State::streaming; }
  bool failed() const noexcept { return state_ == State::failed; }
  /// Restarts of the sequence since construction, every reason (back-off episodes included).
  std::uint32_t retries() const noexcept { return retries_; }
  /// Restarts for one reason since construction.
  std::uint32_t restarts(Restart why) const noexcept {
    return restarts_[static_cast<std::size_t>(why)];
  }
  Restart last_restart() const noexcept { return last_restart_; }
  /// Retries spent in the current episode (0 once streaming).
  int episode_retries() const noexcept { return episode_retries_; }
  /// Times streaming was reached after a restart (the first enable not counted).
  std::uint32_t reenables() const noexcept { return reenables_; }
  /// Episodes that used up their retries since construction.
  std::uint32_t failures() const noexcept { return failures_; }
  /// Episodes given up since the axis last streamed.
  std::uint32_t consecutive_failures() const noexcept { return consecutive_failures_; }
  /// Bumped whenever the state, the last restart or a count above changes: what is derived from
  /// them is derived again only when this moved.
  std::uint32_t changes() const noexcept { return changes_; }
  /// The back-off the axis waits now (while failed), ns.
  std::int64_t backoff_ns() const noexcept { return backoff_ns_; }

 private:
  /// A reset or loss seen: the sequence starts over, within the episode's budget.
  void retry(Restart why, std::int64_t now_ns) noexcept;
  void begin(Restart why) noexcept;
  Restart reset_sign(const AxisObservation& obs, std::int64_t now_ns) const noexcept;
  /// A firmware reply now may answer a request of ours: one that timed out, answered late (a
  /// starved loop, a busy bus) after its retry was answered, is no reset.
  bool reply_expected(std::int64_t now_ns) const noexcept;

  BoardLifecycleParams params_;
  State state_ = State::handshaking;
  std::uint8_t next_ = 0;                  ///< index into kEnableSequence
  std::int64_t handshake_sent_ns_ = kNever;  ///< when GET_FIRMWARE_VERSION went out (this attempt)
  std::int64_t set_mode_sent_ns_ = kNever;  ///< when SET_CONTROL_MODE(velocity) went out
  bool queried_ = false;                   ///< GET_CONTROL_MODE asked in this attempt
  std::int64_t confirmed_stamp_ns_ = kNever;  ///< the report that confirmed velocity mode
  std::int64_t heard_ns_ = kNever;          ///< the axis' last frame at the previous update
  bool silence_seen_ = false;  ///< an update saw it silent longer than silent_timeout_ns
  std::int64_t firmware_seen_ns_ = kNever;  ///< the newest firmware reply taken into account
  std::int64_t last_request_ns_ = kNever;   ///< our last GET_FIRMWARE_VERSION
  std::uint32_t unanswered_ = 0;            ///< our GET_FIRMWARE_VERSIONs not answered yet
  std::int64_t failed_ns_ = kNever;         ///< when the episode was given up
  std::int64_t backoff_ns_;
  bool streamed_ = false;                   ///< streaming was reached at least once
  Restart last_restart_ = Restart::none;
  int episode_retries_ = 0;
  std::uint32_t retries_ = 0;
  std::uint32_t reenables_ = 0;
  std::uint32_t failures_ = 0;
  std::uint32_t consecutive_failures_ = 0;
  std::array<std::uint32_t, kRestartKinds> restarts_{};
  std::uint32_t changes_ = 0;
};

const char* to_string(BoardLifecycle::State state) noexcept;
/// "its broadcasts stopped and came again", ...: why a sequence started over, for the log.
const char* to_string(BoardLifecycle::Restart why) noexcept;

}  // namespace gazestab::loop
