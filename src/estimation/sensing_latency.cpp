#include "estimation/sensing_latency.hpp"

#include <algorithm>
#include <cmath>

#include "common/finite.hpp"

namespace gazestab::est {

SensingLatency::SensingLatency(const SensingLatencyParams& params, double configured_s) noexcept
    : params_(params),
      // A configured latency beyond the bounds widens them: the settings' value is never cut.
      configured_s_(std::max(configured_s, params.min_s)),
      estimate_s_(configured_s_),
      measured_s_(configured_s_),
      offered_s_(configured_s_) {
  restart();
}

void SensingLatency::restart() noexcept {
  estimate_s_ = configured_s_;
  measured_s_ = configured_s_;
  offered_s_ = configured_s_;
  settled_ = false;
  samples_ = 0;
  reset();
}

void SensingLatency::reset() noexcept {
  e_valid_.fill(false);
  e_.fill(Eigen::Vector3d::Zero());
  g_valid_.fill(false);
  head_ = 0;
  g_head_ = 0;
  C_.fill(0.0);
  energy_g_ = energy_e_ = weight_ = offset_sum_ = 0.0;
  peak_correlation_ = 0.0;
  q_head_ = q_count_ = 0;
  lead_s_ = 0.0;
  have_last_ = false;
  clock_.reset();
  now_s_ = 0.0;
  since_offer_s_ = 0.0;
}

bool SampleClock::tick(double r) noexcept {
  if (!started_) {
    started_ = true;
    time_s_ = r;
    reads_ = std::max(reads_, 1);
    return period_s_ > 0.0;
  }
  reads_ = std::min(reads_ + 1, kMaxReads);
  const double n = reads_;
  const double alpha = std::max(kPhaseGain, 2.0 * (2.0 * n - 1.0) / (n * (n + 1.0)));
  const double beta = std::max(kPeriodGain, 6.0 / (n * (n + 1.0)));
  // Reads missed since the last: skip - 1.
  const double skip = period_s_ > 0.0 ? std::max(1.0, std::round((r - time_s_) / period_s_)) : 1.0;
  const double err = r - (time_s_ + skip * period_s_);
  time_s_ += skip * period_s_ + alpha * err;
  period_s_ += beta * err / skip;
  return period_s_ > 0.0;
}

const Eigen::Vector3d* SensingLatency::encoder_rate(int lag) const noexcept {
  const auto i = static_cast<std::size_t>(head_ - lag) & (kMaxLags - 1);  // kMaxLags: a power of two
  return e_valid_[i] ? &e_[i] : nullptr;
}

void SensingLatency::push_encoder_sample(const JointPositions& q_TN, double q_age_s,
                                         double dt) noexcept {
  if (!q_TN.allFinite()) {
    q_count_ = 0;
    have_last_ = false;
    return;
  }
  const double t = now_s_ - q_age_s;
  const bool newer = q_count_ == 0 || t > q_time_[static_cast<std::size_t>(q_head_)];
  if (!(q_age_s < dt) || !newer) return;
  q_head_ = (q_head_ + 1) % kEncoderSamples;
  q_[static_cast<std::size_t>(q_head_)] = q_TN;
  q_time_[static_cast<std::size_t>(q_head_)] = t;
  q_count_ = std::min(q_count_ + 1, kEncoderSamples);
}

bool SensingLatency::encoder_at(double x, JointPositions& q) const noexcept {
  // From the newest back to the first sample at or before x; x newer than the newest: unknown.
  int i = q_head_;
  const auto at = [](int k) {
    return static_cast<std::size_t>((k + kEncoderSamples) % kEncoderSamples);
  };
  if (q_count_ == 0 || x > q_time_[at(i)]) return false;
  for (int n = 1; q_time_[at(i)] > x; ++n, --i) {
    if (n == q_count_) return false;
  }
  q = q_[at(i)];
  if (i == q_head_) return true;
  const double t0 = q_time_[at(i)], t1 = q_time_[at(i + 1)];
  q += (q_[at(i + 1)] - q) * ((x - t0) / (t1 - t0));
  return true;
}

void SensingLatency::push_encoder_rate(const Eigen::Matrix<double, 3, 6>& J_w, double tau,
                                       double h) noexcept {
  head_ = (head_ + 1) & (kMaxLags - 1);
  const auto i = static_cast<std::size_t>(head_);
  e_valid_[i] = false;
  e_[i].setZero();  // an invalid e adds g.e = 0 to its lag in correlate()
  // At most a period: the lags' room below (kGyroDelayCycles) as with the encoders' age; a
  // later encoder sample leaves e invalid.
  if (q_count_ > 0) {
    lead_s_ = std::max(lead_s_, std::min(tau - q_time_[static_cast<std::size_t>(q_head_)], h));
  }
  const double x = tau - lead_s_;
  JointPositions q;
  if (!all_finite(J_w) || !encoder_at(x, q)) {
    have_last_ = false;
    return;
  }
  const double span = x - x_last_;
  if (have_last_ && span > 0.5 * h) {
    e_[i].noalias() = J_w * ((q - q_last_) / span);
    e_valid_[i] = true;
    e_lag_s_ = tau - (x - 0.5 * span);  // e_k is the motion at x - span/2
  }
  q_last_ = q;
  x_last_ = x;
  have_last_ = true;
}

bool SensingLatency::correlate(const Eigen::Vector3d& g, double g_offset_s, double h) noexcept {
  const Eigen::Vector3d* e_now = encoder_rate(0);
  if (e_now == nullptr || e_now->isZero() || g.norm() < kMinRate) return false;
  const double lambda = lambda_(h, [this](double p) { return std::exp(-p / params_.memory_s); });
  // Invalid entries of e_ are zero: g.e = +-0 leaves lambda C as a skipped lag would. g held in
  // registers: a reference might alias C_, read again after every store.
  const Eigen::Vector3d g_k = g;
  for (int j = 0; j < kMaxLags; ++j) {
    const auto i = static_cast<std::size_t>(head_ - j) & (kMaxLags - 1);
    C_[static_cast<std::size_t>(j)] = lambda * C_[static_cast<std::size_t>(j)] + g_k.dot(e_[i]);
  }
  energy_g_ = lambda * energy_g_ + g.squaredNorm();
  energy_e_ = lambda * energy_e_ + e_now->squaredNorm();
  offset_sum_ = lambda * offset_sum_ + e_lag_s_ + g_offset_s;
  weight_ = lambda * weight_ + 1.0;
  ++samples_;
  return true;
}

bool SensingLatency::peak(double h, double& L) noexcept {
  const int lags = std::clamp(static_cast<int>(std::ceil(params_.max_s / h)) + kGyroDelayCycles + 2,
                              3, kMaxLags);
  int best = 0;
  for (int j = 1; j < lags; ++j) {
    if (C_[static_cast<std::size_t>(j)] > C_[static_cast<std::size_t>(best)]) best = j;
  }
  peak_correlation_ = C_[static_cast<std::size_t>(best)] / std::sqrt(energy_g_ * energy_e_ + 1e-300);
  if (weight_ < kMinSamples || peak_correlation_ < kMinCorrelation) return false;
  double delta = 0.0;
  if (best > 0 && best + 1 < lags) {
    const double c_m = C_[static_cast<std::size_t>(best - 1)];
    const double c_0 = C_[static_cast<std::size_t>(best)];
    const double c_p = C_[static_cast<std::size_t>(best + 1)];
    const double curvature = c_m - 2.0 * c_0 + c_p;
    if (curvature < 0.0) delta = std::clamp(0.5 * (c_m - c_p) / curvature, -0.5, 0.5);
  }
  L = (best + delta - kGyroDelayCycles) * h + offset_sum_ / weight_ + kBoardCycleS -
      kSampleHoldFraction * h;
  return std::isfinite(L);
}

bool SensingLatency::update(const Eigen::Matrix<double, 3, 6>& J_w,
                            const Eigen::Matrix<double, 6, 1>& q_TN, double q_age_s,
                            const Eigen::Vector3d& g, bool gyro_new, double gyro_age_s,
                            double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return false;
  since_offer_s_ += dt;
  now_s_ += dt;
  push_encoder_sample(q_TN, q_age_s, dt);
  if (gyro_new) correlate_sample(J_w, g, gyro_age_s, dt);
  if (since_offer_s_ < kUpdatePeriodS || std::abs(estimate_s_ - offered_s_) < 1e-5) return false;
  since_offer_s_ = 0.0;
  offered_s_ = estimate_s_;
  return true;
}

void SensingLatency::correlate_sample(const Eigen::Matrix<double, 3, 6>& J_w,
                                      const Eigen::Vector3d& g, double gyro_age_s,
                                      double dt) noexcept {
  const double r = now_s_ - gyro_age_s;
  if (!std::isfinite(r)) return;
  if (clock_.started() && r - clock_.time_s() > kMaxSampleGapS + dt) {
    clock_.restart();  // the lags' grid is broken across a gap
    have_last_ = false;
  }
  if (!clock_.tick(r)) return;
  const double tau = clock_.time_s();
  const double h = clock_.period_s();
  push_encoder_rate(J_w, tau, h);
  g_head_ = (g_head_ + 1) % (kGyroDelayCycles + 1);
  const auto gi = static_cast<std::size_t>(g_head_);
  g_valid_[gi] = g.allFinite();
  g_[gi] = g;
  g_offset_[gi] = r - tau;
  // The oldest entry of the ring: the gyro kGyroDelayCycles samples ago.
  const auto delayed = static_cast<std::size_t>((g_head_ + 1) % (kGyroDelayCycles + 1));
  double L = 0.0;
  if (g_valid_[delayed] && correlate(g_[delayed], g_offset_[delayed], h) && peak(h, L)) {
    measured_s_ = std::clamp(L, params_.min_s, std::max(params_.max_s, configured_s_));
    const double step = params_.max_rate_s_per_s * h;
    const double move = measured_s_ - estimate_s_;
    estimate_s_ += std::clamp(move, -step, step);
    settled_ = std::abs(move) <= step;
  }
}

}  // namespace gazestab::est
