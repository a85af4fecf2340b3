#include "estimation/stability_guard.hpp"

#include <algorithm>
#include <cmath>

namespace gazestab::est {

const char* to_string(GuardState state) noexcept {
  const auto i = static_cast<std::size_t>(state);
  return i < kGuardStateNames.size() ? kGuardStateNames[i].data() : "unknown";
}

StabilityGuard::StabilityGuard(const StabilityGuardParams& params) noexcept : params_(params) {
  params_.reversals = std::clamp(params_.reversals, 2, kMaxReversals);
  reset();
}

void StabilityGuard::reset() noexcept {
  status_ = GuardStatus{};
  status_.state = params_.enabled ? GuardState::watching : GuardState::off;
  t_s_ = 0.0;
  fallen_back_at_s_ = 0.0;
  clear_history();
}

void StabilityGuard::clear_history() noexcept {
  direction_.fill(0);
  started_.fill(false);
  count_.fill(0);
  newest_.fill(0);
}

double StabilityGuard::update(const Eigen::Vector3d& u, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return status_.horizon_scale;
  t_s_ += dt;
  switch (status_.state) {
    case GuardState::watching:
      if (detects_limit_cycle(u)) trip();
      break;
    case GuardState::fallen_back:
      if (t_s_ - fallen_back_at_s_ >= params_.retry_after_s) {
        retry();
        break;
      }
      [[fallthrough]];
    case GuardState::locked:
      if (t_s_ - fallen_back_at_s_ >= params_.window_s && detects_limit_cycle(u)) open_loop();
      break;
    case GuardState::off:
    case GuardState::open_loop:
      break;
  }
  return status_.horizon_scale;
}

bool StabilityGuard::detects_limit_cycle(const Eigen::Vector3d& u) noexcept {
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(u(i)) && reversed(i, u(i)) && limit_cycle(i)) return true;
  }
  return false;
}

double StabilityGuard::swing_rad_s() const noexcept {
  const bool probation = status_.state == GuardState::watching && status_.retries > 0;
  return probation ? kProbationSwingFactor * params_.swing_rad_s : params_.swing_rad_s;
}

bool StabilityGuard::reversed(int i, double u) noexcept {
  const auto k = static_cast<std::size_t>(i);
  if (!started_[k]) {
    high_(i) = low_(i) = u;
    started_[k] = true;
    return false;
  }
  high_(i) = std::max(high_(i), u);
  low_(i) = std::min(low_(i), u);
  // A turn of at least the swing from the extreme of the current direction; the first turn only
  // sets the direction (a ramp that stops is not a reversal).
  const std::int8_t before = direction_[k];
  const double swing = swing_rad_s();
  if (before >= 0 && high_(i) - u >= swing) {
    direction_[k] = -1;
    low_(i) = u;
  } else if (before <= 0 && u - low_(i) >= swing) {
    direction_[k] = 1;
    high_(i) = u;
  } else {
    return false;
  }
  return before != 0;
}

bool StabilityGuard::limit_cycle(int i) noexcept {
  const auto k = static_cast<std::size_t>(i);
  auto& ring = reversal_s_[k];
  newest_[k] = (newest_[k] + 1) % kMaxReversals;
  ring[static_cast<std::size_t>(newest_[k])] = t_s_;
  count_[k] = std::min(count_[k] + 1, kMaxReversals);
  if (count_[k] < params_.reversals) return false;
  // The R-th newest reversal (the newest is the first).
  const int oldest = (newest_[k] - (params_.reversals - 1) + kMaxReversals) % kMaxReversals;
  return t_s_ - ring[static_cast<std::size_t>(oldest)] <= params_.window_s;
}

void StabilityGuard::trip() noexcept {
  ++status_.trips;
  status_.horizon_scale = 0.0;
  trip_latency_s_ = latency_s_;
  const bool retries_left = static_cast<int>(status_.retries) < params_.max_retries;
  status_.state = retries_left ? GuardState::fallen_back : GuardState::locked;
  fallen_back_at_s_ = t_s_;
  clear_history();
}

void StabilityGuard::open_loop() noexcept {
  ++status_.trips;
  trip_latency_s_ = latency_s_;
  status_.state = GuardState::open_loop;
  clear_history();
}

void StabilityGuard::retry() noexcept {
  ++status_.retries;
  status_.horizon_scale = std::pow(kRetryHorizonFactor, static_cast<double>(status_.retries));
  status_.state = GuardState::watching;
  clear_history();
}

void StabilityGuard::set_model_latency(double latency_s, bool settled) noexcept {
  if (!std::isfinite(latency_s)) return;
  latency_s_ = latency_s;
  const bool tripped = status_.state == GuardState::fallen_back ||
                       status_.state == GuardState::locked || status_.state == GuardState::open_loop;
  if (tripped && settled && static_cast<int>(status_.rearms) < kMaxRearms &&
      std::abs(latency_s - trip_latency_s_) >= kRearmLatencyS) {
    ++status_.rearms;
    retry();
  }
}

}  // namespace gazestab::est
