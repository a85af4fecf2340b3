#include "loop/motion_plausibility.hpp"

#include <algorithm>
#include <cmath>

#include "loop/stamp.hpp"

namespace gazestab::loop {
namespace {

/// Two encoder samples further apart than this give no velocity (the axis was silent).
constexpr std::int64_t kMaxSampleGapNs = 100'000'000;
/// A gross mismatch (beyond the absolute tolerance plus this share: more than 5x off, as a 16x
/// velocity scale is) trips after kGrossWindowS instead of the window: at 16x the joint would
/// cover its range within a long window.
constexpr double kGrossShare = 0.8;
constexpr double kGrossWindowS = 0.03;

est::JointResponseModel model_of(const SecondOrderResponse& r) noexcept {
  auto m = est::JointResponseModel::second_order(r.gain, r.natural_period_s, r.damping,
                                                 r.dead_time_s + kBoardCycleS);
  // step() takes the reference of the previous cycle: it has been on the bus for one period.
  m.set_input_age_cycles(1);
  return m;
}

}  // namespace

MotionPlausibility::MotionPlausibility(const MotionPlausibilityParams& params,
                                       const RobotDescription& robot) noexcept
    : params_(params),
      alpha_(params.filter_time_constant_s > 0.0
                 ? 1.0 - std::exp(-params.period_s / params.filter_time_constant_s)
                 : 1.0),
      neck_(model_of(params.neck)),
      eyes_(model_of(params.eyes)) {
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const JointSpec& spec = robot.joint(static_cast<Joint>(kNumTorsoJoints + i));
    judged_min_deg_[k] = std::min(spec.min_deg, spec.max_deg) + params.limit_margin_deg;
    judged_max_deg_[k] = std::max(spec.min_deg, spec.max_deg) - params.limit_margin_deg;
  }
  stamp_prev_ns_.fill(kNever);
}

int MotionPlausibility::step(const std::array<JointMotionInput, kNumHeadJoints>& in) noexcept {
  Eigen::Vector3d u_neck;
  Eigen::Vector3d u_eyes;
  for (int i = 0; i < 3; ++i) {
    u_neck(i) = in[static_cast<std::size_t>(i)].commanded_deg_s;
    u_eyes(i) = in[static_cast<std::size_t>(i + 3)].commanded_deg_s;
  }
  const Eigen::Vector3d& y_neck = neck_.step(u_neck, params_.period_s);
  const Eigen::Vector3d& y_eyes = eyes_.step(u_eyes, params_.period_s);
  int tripped = kNone;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    differentiate(i, in[k]);
    const double y = i < 3 ? y_neck(i) : y_eyes(i - 3);
    v_m_[k] += alpha_ * (v_raw_[k] - v_m_[k]);
    v_e_[k] += alpha_ * (y - v_e_[k]);
    const bool judged = params_.enabled && in[k].judged && valid_[k] && !near_limit(i, in[k].q_deg);
    const double tolerance =
        params_.tolerance_deg_s + params_.tolerance_share * std::max(std::abs(v_m_[k]), std::abs(v_e_[k]));
    if (!judged || !(std::abs(v_m_[k] - v_e_[k]) > tolerance)) {
      mismatch_s_[k] = 0.0;
      continue;
    }
    mismatch_s_[k] += params_.period_s;
    const double larger = std::max(std::abs(v_m_[k]), std::abs(v_e_[k]));
    const bool gross = std::abs(v_m_[k] - v_e_[k]) > params_.tolerance_deg_s + kGrossShare * larger;
    const double window_s = gross ? std::min(kGrossWindowS, params_.window_s) : params_.window_s;
    // The window in whole periods (a float sum of periods can fall short of it by an ulp).
    if (mismatch_s_[k] >= window_s - 1e-9 && tripped == kNone) {
      tripped = i;
      mismatch_s_[k] = 0.0;
    }
  }
  return tripped;
}

void MotionPlausibility::differentiate(int i, const JointMotionInput& in) noexcept {
  const auto k = static_cast<std::size_t>(i);
  if (in.q_stamp_ns == stamp_prev_ns_[k]) return;  // no new sample: the last velocity holds
  const std::int64_t dt_ns = in.q_stamp_ns - stamp_prev_ns_[k];
  valid_[k] = stamp_prev_ns_[k] != kNever && dt_ns > 0 && dt_ns <= kMaxSampleGapNs &&
              std::isfinite(in.q_deg);
  v_raw_[k] = valid_[k] ? (in.q_deg - q_prev_deg_[k]) / (static_cast<double>(dt_ns) * 1e-9) : 0.0;
  q_prev_deg_[k] = in.q_deg;
  stamp_prev_ns_[k] = in.q_stamp_ns;
}

bool MotionPlausibility::near_limit(int i, double q_deg) const noexcept {
  const auto k = static_cast<std::size_t>(i);
  return q_deg <= judged_min_deg_[k] || q_deg >= judged_max_deg_[k];
}

}  // namespace gazestab::loop
