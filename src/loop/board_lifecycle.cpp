#include "loop/board_lifecycle.hpp"

#include <algorithm>

#include "icub_can/icub_can_protocol.hpp"

namespace gazestab::loop {
namespace {

constexpr auto kVelocity = static_cast<std::uint8_t>(icub_can::ControlMode::velocity);
constexpr auto kHwFault = static_cast<std::uint8_t>(icub_can::ControlMode::hwFault);

}  // namespace

const char* to_string(BoardLifecycle::State state) noexcept {
  switch (state) {
    case BoardLifecycle::State::handshaking: return "handshaking";
    case BoardLifecycle::State::enabling: return "enabling";
    case BoardLifecycle::State::confirming: return "confirming velocity mode";
    case BoardLifecycle::State::streaming: return "streaming";
    case BoardLifecycle::State::failed: return "failed";
  }
  return "?";
}

const char* to_string(BoardLifecycle::Restart why) noexcept {
  using R = BoardLifecycle::Restart;
  switch (why) {
    case R::none: return "none";
    case R::handshake_timeout: return "GET_FIRMWARE_VERSION unanswered";
    case R::confirm_timeout: return "velocity mode not confirmed";
    case R::silent: return "silent while the other head boards talk";
    case R::broadcast_gap: return "its broadcasts stopped and came again (reset)";
    case R::mode_changed: return "its control mode changed without our command";
    case R::firmware_reply: return "it answered a firmware-version request we did not send (reset)";
    case R::back_off: return "retry after the back-off";
    case R::requested: return "re-enable requested";
  }
  return "?";
}

void BoardLifecycle::update(const AxisObservation& obs, std::int64_t now_ns) noexcept {
  const Restart sign = reset_sign(obs, now_ns);
  if (unanswered_ > 0 && now_ns - last_request_ns_ > kLateReplyNs) unanswered_ = 0;  // forgotten
  if (obs.firmware_stamp_ns > firmware_seen_ns_ && unanswered_ > 0) --unanswered_;
  // A gap counts only when a cycle saw the silence: after a stalled loop the frames queued in the
  // socket are read at once, stamped with the late read time, and no board has reset.
  if (obs.heard_ns > heard_ns_) {
    silence_seen_ = false;
  } else if (heard_ns_ != kNever && now_ns - heard_ns_ > params_.silent_timeout_ns) {
    silence_seen_ = true;
  }
  heard_ns_ = std::max(heard_ns_, obs.heard_ns);
  firmware_seen_ns_ = std::max(firmware_seen_ns_, obs.firmware_stamp_ns);
  if (state_ == State::failed) {
    const bool faulted = obs.mode == kHwFault;
    if (now_ns - failed_ns_ >= backoff_ns_ && obs.heard_ns > failed_ns_ && !faulted) {
      restart(Restart::back_off);
      backoff_ns_ = std::min(2 * backoff_ns_, params_.backoff_max_ns);  // for the next failure
    }
    return;
  }
  if (sign != Restart::none) {
    retry(sign, now_ns);
    return;
  }
  switch (state_) {
    case State::handshaking:
      if (handshake_sent_ns_ == kNever) break;
      // The board answers our request within a cycle: any reply from then on is to it.
      if (obs.firmware_stamp_ns >= handshake_sent_ns_) {
        state_ = State::enabling;
        next_ = 1;
        ++changes_;
      } else if (now_ns - handshake_sent_ns_ >= params_.handshake_timeout_ns) {
        retry(Restart::handshake_timeout, now_ns);
      }
      break;
    case State::enabling:
      break;
    case State::confirming:
      // Only a report that arrived after the SET_CONTROL_MODE counts: an older one says nothing
      // about this attempt. A fresh non-velocity report may still predate the board's switch
      // (it crossed our frame on the bus), so only the timeout gives up.
      if (obs.mode_stamp_ns >= set_mode_sent_ns_ && obs.mode == kVelocity) {
        state_ = State::streaming;
        confirmed_stamp_ns_ = obs.mode_stamp_ns;
        episode_retries_ = 0;
        backoff_ns_ = params_.backoff_ns;
        consecutive_failures_ = 0;
        if (streamed_) ++reenables_;
        streamed_ = true;
        ++changes_;
      } else if (now_ns - set_mode_sent_ns_ >= params_.confirm_timeout_ns) {
        retry(Restart::confirm_timeout, now_ns);
      }
      break;
    case State::streaming:
      if (obs.mode_stamp_ns > confirmed_stamp_ns_ && obs.mode == kVelocity) {
        confirmed_stamp_ns_ = obs.mode_stamp_ns;
      }
      break;
    case State::failed:
      break;
  }
}

bool BoardLifecycle::reply_expected(std::int64_t now_ns) const noexcept {
  return unanswered_ > 0 && now_ns - last_request_ns_ <= kLateReplyNs;
}

BoardLifecycle::Restart BoardLifecycle::reset_sign(const AxisObservation& obs,
                                                   std::int64_t now_ns) const noexcept {
  // While handshaking the sequence is at its start already: a board coming back, or another
  // host's handshake, changes nothing.
  if (state_ == State::handshaking || state_ == State::failed) return Restart::none;
  if (obs.firmware_stamp_ns > firmware_seen_ns_ && !reply_expected(now_ns)) {
    return Restart::firmware_reply;
  }
  if (silence_seen_ && obs.heard_ns > heard_ns_) return Restart::broadcast_gap;
  if (state_ != State::streaming) return Restart::none;
  // Another host (or a reboot: the boards start idle) switched it: it refuses our references.
  if (obs.mode_stamp_ns > confirmed_stamp_ns_ && obs.mode != kVelocity && obs.mode != kHwFault) {
    return Restart::mode_changed;
  }
  if (obs.head_heard_ns - obs.heard_ns > params_.silent_timeout_ns) return Restart::silent;
  return Restart::none;
}

void BoardLifecycle::sent(Frame frame, std::int64_t now_ns) noexcept {
  if (frame == Frame::get_control_mode) {
    queried_ = true;
    return;
  }
  if (state_ == State::handshaking && frame == Frame::firmware_version) {
    handshake_sent_ns_ = last_request_ns_ = now_ns;
    ++unanswered_;
    return;
  }
  if (state_ != State::enabling || frame != kEnableSequence[next_]) return;
  if (++next_ < kEnableSequence.size()) return;
  state_ = State::confirming;
  set_mode_sent_ns_ = now_ns;
  queried_ = false;
  ++changes_;
}

void BoardLifecycle::restart(Restart why) noexcept {
  episode_retries_ = 0;
  begin(why);
}

void BoardLifecycle::retry(Restart why, std::int64_t now_ns) noexcept {
  if (episode_retries_ >= params_.max_retries) {
    state_ = State::failed;
    failed_ns_ = now_ns;
    ++failures_;
    ++consecutive_failures_;
    ++changes_;
    return;
  }
  ++episode_retries_;
  begin(why);
}

void BoardLifecycle::begin(Restart why) noexcept {
  ++retries_;
  ++restarts_[static_cast<std::size_t>(why)];
  last_restart_ = why;
  ++changes_;
  state_ = State::handshaking;
  next_ = 0;
  handshake_sent_ns_ = kNever;
  set_mode_sent_ns_ = kNever;
  queried_ = false;
}

}  // namespace gazestab::loop
