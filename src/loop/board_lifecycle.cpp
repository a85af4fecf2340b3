#include "loop/board_lifecycle.hpp"

#include "icub_can/icub_can_protocol.hpp"

namespace gazestab::loop {
namespace {

constexpr auto kVelocity = static_cast<std::uint8_t>(icub_can::ControlMode::velocity);
constexpr auto kHwFault = static_cast<std::uint8_t>(icub_can::ControlMode::hwFault);

}  // namespace

const char* to_string(BoardLifecycle::State state) noexcept {
  switch (state) {
    case BoardLifecycle::State::enabling: return "enabling";
    case BoardLifecycle::State::confirming: return "confirming velocity mode";
    case BoardLifecycle::State::streaming: return "streaming";
    case BoardLifecycle::State::failed: return "failed";
  }
  return "?";
}

void BoardLifecycle::update(const AxisObservation& obs, std::int64_t now_ns) noexcept {
  switch (state_) {
    case State::enabling:
    case State::failed:
      break;
    case State::confirming:
      // Only a report that arrived after the SET_CONTROL_MODE counts: an older one says nothing
      // about this attempt. A fresh non-velocity report may still predate the board's switch
      // (it crossed our frame on the bus), so only the timeout gives up.
      if (obs.mode_stamp_ns >= set_mode_sent_ns_ && obs.mode == kVelocity) {
        state_ = State::streaming;
        confirmed_stamp_ns_ = obs.mode_stamp_ns;
        episode_retries_ = 0;
      } else if (now_ns - set_mode_sent_ns_ >= params_.confirm_timeout_ns) {
        retry();
      }
      break;
    case State::streaming:
      if (obs.mode_stamp_ns > confirmed_stamp_ns_) {
        if (obs.mode == kVelocity) {
          confirmed_stamp_ns_ = obs.mode_stamp_ns;
        } else if (obs.mode != kHwFault) {
          retry();  // another host (or a reboot) switched it: the board refuses our references
          break;
        }
      }
      if (obs.head_heard_ns - obs.heard_ns > params_.silent_timeout_ns) retry();
      break;
  }
}

BoardLifecycle::Frame BoardLifecycle::pending(std::int64_t now_ns) const noexcept {
  if (state_ == State::enabling) return kEnableSequence[next_];
  if (state_ == State::confirming && !queried_ &&
      now_ns - set_mode_sent_ns_ >= params_.mode_query_delay_ns) {
    return Frame::get_control_mode;
  }
  return Frame::none;
}

void BoardLifecycle::sent(Frame frame, std::int64_t now_ns) noexcept {
  if (frame == Frame::get_control_mode) {
    queried_ = true;
    return;
  }
  if (state_ != State::enabling || frame != kEnableSequence[next_]) return;
  if (++next_ < kEnableSequence.size()) return;
  state_ = State::confirming;
  set_mode_sent_ns_ = now_ns;
  queried_ = false;
}

void BoardLifecycle::retry() noexcept {
  if (episode_retries_ >= params_.max_retries) {
    state_ = State::failed;
    return;
  }
  ++episode_retries_;
  ++retries_;
  state_ = State::enabling;
  next_ = 0;
}

}  // namespace gazestab::loop
