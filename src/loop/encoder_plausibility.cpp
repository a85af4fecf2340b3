#include "loop/encoder_plausibility.hpp"

#include <algorithm>
#include <cmath>

namespace gazestab::loop {

EncoderPlausibility::EncoderPlausibility(const RobotDescription& robot,
                                         const EncoderPlausibilityParams& params) noexcept
    : params_(params) {
  for (int i = 0; i < kNumJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    min_deg_[k] = robot.joints[k].min_deg - params.limit_margin_deg;
    max_deg_[k] = robot.joints[k].max_deg + params.limit_margin_deg;
    max_vel_deg_s_[k] = robot.joints[k].max_vel_deg_s;
  }
}

bool EncoderPlausibility::within_reach(Joint j, double from_deg, std::int64_t from_ns,
                                       double to_deg, std::int64_t to_ns) const noexcept {
  const double dt_s = static_cast<double>(std::max<std::int64_t>(to_ns - from_ns, 0)) * 1e-9;
  const double reach = max_vel_deg_s_[static_cast<std::size_t>(index(j))] * params_.jump_factor * dt_s +
                       params_.jump_margin_deg;
  return std::abs(to_deg - from_deg) <= reach;
}

EncoderPlausibility::Verdict EncoderPlausibility::judge(Joint j, double q_deg, std::int64_t rx_ns,
                                                        double last_deg,
                                                        std::int64_t last_ns) noexcept {
  const auto k = static_cast<std::size_t>(index(j));
  Track& t = tracks_[k];
  // !(a <= q && q <= b) is also true for NaN.
  if (!(min_deg_[k] <= q_deg && q_deg <= max_deg_[k])) {
    ++counters_.out_of_limits;
    return reject(j, Verdict::out_of_limits, q_deg, rx_ns, false);
  }
  // A frame that follows a rejected jump belongs to it (the reach from the last accepted frame
  // grows with time and would let a re-zeroed encoder in unnoticed): it settles or it ends.
  const bool follows_jump =
      t.candidate_ns != kNever && within_reach(j, t.candidate_deg, t.candidate_ns, q_deg, rx_ns);
  if (!follows_jump && (last_ns == kNever || within_reach(j, last_deg, last_ns, q_deg, rx_ns))) {
    accepted(t, rx_ns);
    return Verdict::accept;
  }
  ++counters_.jumps;
  return reject(j, Verdict::jump, q_deg, rx_ns, follows_jump);
}

EncoderPlausibility::Verdict EncoderPlausibility::reject(Joint j, Verdict why, double q_deg,
                                                         std::int64_t rx_ns,
                                                         bool consistent) noexcept {
  Track& t = tracks_[static_cast<std::size_t>(index(j))];
  if (!consistent) t.candidate_since_ns = rx_ns;
  // A value outside the limits is never re-anchored to.
  t.candidate_ns = why == Verdict::jump ? rx_ns : kNever;
  t.candidate_deg = q_deg;
  t.rejected_ns = rx_ns;
  t.excess = std::min(t.excess + 1, 2 * params_.reject_count);
  if (t.excess >= params_.reject_count) t.implausible = true;
  if (consistent && rx_ns - t.candidate_since_ns >= params_.settle_ns) {
    ++counters_.reanchors;
    last_reanchored_ = j;
    t.candidate_ns = kNever;
    return Verdict::reanchored;  // still implausible until the excess drains
  }
  return why;
}

void EncoderPlausibility::accepted(Track& t, std::int64_t rx_ns) noexcept {
  t.candidate_ns = kNever;
  t.excess = std::max(t.excess - 1, 0);
  // Plausible again only after a settle time without a rejection: garbage interleaved with the
  // board's own broadcasts would otherwise toggle the safe state (and the log) at its own rate.
  if (t.excess == 0 && rx_ns - t.rejected_ns >= params_.settle_ns) t.implausible = false;
}

std::uint16_t EncoderPlausibility::implausible_mask() const noexcept {
  std::uint16_t mask = 0;
  for (int i = 0; i < kNumJoints; ++i) {
    if (tracks_[static_cast<std::size_t>(i)].implausible) mask |= static_cast<std::uint16_t>(1U << i);
  }
  return mask;
}

}  // namespace gazestab::loop
