// Encoder plausibility: a POSITION broadcast is believed only if the joint could be there. A
// position outside the joint's limits (plus a margin), not finite, or away from the last accepted
// one by more than the joint can move in the time between their receive stamps (its velocity
// limit from the robot description x a factor, plus a margin) is rejected: the position and its
// stamp stay as they were, and the rejection is counted by kind. A joint whose rejections
// outnumber its accepted frames by `reject_count` (a leaky count, so garbage interleaved with the
// board's own broadcasts is caught too) is implausible until the count drains back to zero.
// An encoder that re-zeroes or a board that resets jumps once and then moves consistently from
// the new value: frames within reach of the rejected jump belong to it (rejected too, however
// long since the last accepted frame), and after `settle_ns` of them the new value is accepted as
// re-anchored; the joint stays implausible while it settles and until the count has drained.
// Pure, allocation-free, real-time safe.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "robot/robot_description.hpp"
#include "loop/stamp.hpp"

namespace gazestab::loop {

/// Settings keys, units, ranges and defaults: settings schema ([can] encoder_*).
struct EncoderPlausibilityParams {
  double limit_margin_deg = 5.0;   ///< accepted beyond the joint limits by this much
  double jump_factor = 2.0;        ///< x the joint's velocity limit
  double jump_margin_deg = 2.0;    ///< plus this, whatever the time between the frames
  int reject_count = 5;            ///< rejections beyond accepted frames that make a joint implausible
  /// Consistent frames at a new value this long re-anchor it; an implausible joint is plausible
  /// again after this long without a rejection.
  std::int64_t settle_ns = 500'000'000;
};

class EncoderPlausibility {
 public:
  enum class Verdict : std::uint8_t { accept, out_of_limits, jump, reanchored };
  struct Counters {
    std::uint64_t out_of_limits = 0;  ///< outside the limits + margin, or not finite
    std::uint64_t jumps = 0;          ///< faster than the joint can move
    std::uint64_t reanchors = 0;      ///< a jump accepted after it settled
  };

  EncoderPlausibility(const RobotDescription& robot, const EncoderPlausibilityParams& params) noexcept;

  /// Judges joint `j`'s new position `q_deg` received at `rx_ns` against its last accepted one
  /// (`last_deg` at `last_ns`, kNever for none). accept and reanchored: the caller stores it.
  /// Inline: it runs for every axis of every POSITION broadcast.
  Verdict judge(Joint j, double q_deg, std::int64_t rx_ns, double last_deg,
                std::int64_t last_ns) noexcept {
    const auto k = static_cast<std::size_t>(index(j));
    Track& t = tracks_[k];
    // !(a <= q && q <= b) is also true for NaN.
    if (!(min_deg_[k] <= q_deg && q_deg <= max_deg_[k])) {
      ++counters_.out_of_limits;
      return reject(j, Verdict::out_of_limits, q_deg, rx_ns, false);
    }
    if (q_deg == last_deg && accept_unmoved(j, rx_ns, last_ns)) return Verdict::accept;
    // A frame that follows a rejected jump belongs to it (the reach from the last accepted frame
    // grows with time and would let a re-zeroed encoder in unnoticed): it settles or it ends.
    const bool follows_jump =
        t.candidate_ns != kNever && within_reach(k, t.candidate_deg, t.candidate_ns, q_deg, rx_ns);
    if (!follows_jump && (last_ns == kNever || within_reach(k, last_deg, last_ns, q_deg, rx_ns))) {
      accepted(t, rx_ns);
      return Verdict::accept;
    }
    ++counters_.jumps;
    return reject(j, Verdict::jump, q_deg, rx_ns, follows_jump);
  }

  /// judge() of the last accepted position (received at `last_ns`) once more: the same position
  /// (most frames: a joint at rest, or between two of its ticks) is within any reach that is not
  /// negative, so it is accepted without the arithmetic (true, and counted as judge() would)
  /// unless a rejected jump is pending. False: judge() decides.
  bool accept_unmoved(Joint j, std::int64_t rx_ns, std::int64_t last_ns) noexcept {
    Track& t = tracks_[static_cast<std::size_t>(index(j))];
    if (last_ns == kNever || t.candidate_ns != kNever || !unmoved_within_reach_) return false;
    accepted(t, rx_ns);
    return true;
  }

  bool implausible(Joint j) const noexcept { return track(j).implausible; }
  /// Bit index(j) set for each implausible joint.
  std::uint16_t implausible_mask() const noexcept;
  const Counters& counters() const noexcept { return counters_; }
  /// The joint re-anchored most recently (meaningful once counters().reanchors > 0).
  Joint last_reanchored() const noexcept { return last_reanchored_; }

 private:
  struct Track {
    int excess = 0;                  ///< rejections beyond accepted frames, 0 .. 2 reject_count
    bool implausible = false;
    double candidate_deg = 0.0;      ///< the rejected value a re-anchor would start from
    std::int64_t candidate_ns = kNever;   ///< its receive time (kNever: none)
    std::int64_t candidate_since_ns = 0;  ///< first frame of the consistent run
    std::int64_t rejected_ns = kNever;    ///< the latest rejection
  };

  /// Joint k can move from `from_deg` to `to_deg` in the time between the stamps.
  bool within_reach(std::size_t k, double from_deg, std::int64_t from_ns, double to_deg,
                    std::int64_t to_ns) const noexcept {
    const double dt_s = static_cast<double>(std::max<std::int64_t>(to_ns - from_ns, 0)) * 1e-9;
    return std::abs(to_deg - from_deg) <= reach_deg_s_[k] * dt_s + params_.jump_margin_deg;
  }
  Verdict reject(Joint j, Verdict why, double q_deg, std::int64_t rx_ns, bool consistent) noexcept;
  void accepted(Track& t, std::int64_t rx_ns) noexcept {
    t.candidate_ns = kNever;
    if (t.excess == 0 && !t.implausible) return;  // the common case: nothing to drain
    t.excess = std::max(t.excess - 1, 0);
    // Plausible again only after a settle time without a rejection: garbage interleaved with the
    // board's own broadcasts would otherwise toggle the safe state (and the log) at its own rate.
    if (t.excess == 0 && rx_ns - t.rejected_ns >= params_.settle_ns) t.implausible = false;
  }
  const Track& track(Joint j) const noexcept { return tracks_[static_cast<std::size_t>(index(j))]; }

  EncoderPlausibilityParams params_;
  std::array<double, kNumJoints> min_deg_{};
  std::array<double, kNumJoints> max_deg_{};
  std::array<double, kNumJoints> reach_deg_s_{};  ///< the velocity limit x jump_factor
  bool unmoved_within_reach_ = false;  ///< every reach and the margin >= 0 (the settings' ranges)
  std::array<Track, kNumJoints> tracks_{};
  Counters counters_{};
  Joint last_reanchored_ = Joint::torso_yaw;
};

}  // namespace gazestab::loop
