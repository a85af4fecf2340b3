#include "loop/encoder_plausibility.hpp"

#include <algorithm>

namespace gazestab::loop {

EncoderPlausibility::EncoderPlausibility(const RobotDescription& robot,
                                         const EncoderPlausibilityParams& params) noexcept
    : params_(params) {
  for (int i = 0; i < kNumJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    min_deg_[k] = robot.joints[k].min_deg - params.limit_margin_deg;
    max_deg_[k] = robot.joints[k].max_deg + params.limit_margin_deg;
    reach_deg_s_[k] = robot.joints[k].max_vel_deg_s * params.jump_factor;
  }
  unmoved_within_reach_ = params.jump_margin_deg >= 0.0 &&
                          std::all_of(reach_deg_s_.begin(), reach_deg_s_.end(), [](double r) { return r >= 0.0; });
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

std::uint16_t EncoderPlausibility::implausible_mask() const noexcept {
  std::uint16_t mask = 0;
  for (int i = 0; i < kNumJoints; ++i) {
    if (tracks_[static_cast<std::size_t>(i)].implausible) mask |= static_cast<std::uint16_t>(1U << i);
  }
  return mask;
}

}  // namespace gazestab::loop
