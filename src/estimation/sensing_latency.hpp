// Online estimate of the sensing latency L (the gyro's lag, as the loop reads it, behind the
// joints' motion; InternalModelParams::sensing_latency_s) by cross-correlation, model-free, one
// entry k per gyro sample (h_k apart: the IMU's period, whatever the loop's):
//   g_k = R_root_imu w_S                           the bias-free gyro in the root frame, rad/s
//   e_k = J_TN[3:6] (q_TN(t_k - a_k) - q_TN(t_{k-1} - a_{k-1})) / span_k   the encoders' rotation
//   C(j) = sum_k lambda^(age) g_{k-D} . e_{k-j},   j = 0 .. lags-1,   lambda = exp(-h / memory)
// The peak j* of C, refined by a parabola through C(j*-1), C(j*), C(j*+1), is the gyro's lag
// behind e in samples; e_k stands for the motion at t_k - a_k - span_k/2 (a the encoder sample's
// age) and the joints move 1 ms (the boards' cycle) after a command reaches them, so
//   L = (j* + delta - D) h + mean(a + span/2) + 1 ms - mean(gyro sample's age) - dt/2,
// the last term the convention of model_sensing_latency_ms and of `gazestab identify`: the gyro's
// age counts from the loop's read, and its bytes arrived on average half a loop period dt before
// it (the wait for the read, 0..dt and fixed by the MTx's clock against the loop's, is left out:
// with it in, measured, Exp B and C lose 1-2 points on the nominal plant). Per sample, not per
// cycle: a 200 Hz loop holding the 100 Hz sample every other cycle biased L by 2-3 ms.
// A push moves the torso joints and the gyro alike, so it is signal, not a model error. The
// encoders' coarse ticks (0.088 deg) are noise uncorrelated with the gyro: the window averages
// them out. Only samples with a new encoder sample that moved and a turning head (|g| above
// kMinRate) enter C, so a still head changes nothing; the estimate moves only when C's peak is
// clear (normalised correlation above kMinCorrelation over at least kMinSamples), at most
// max_rate_s_per_s, within [min_s, max_s]; a new latency is offered at most every
// kUpdatePeriodS. Fixed size, no heap, noexcept.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "common/per_period.hpp"
#include "robot/head_dynamics.hpp"

namespace gazestab::est {

struct SensingLatencyParams {
  // Settings keys, units, ranges and defaults: settings schema, [estimation] model_latency_*.
  bool enabled = true;
  /// Forgetting time constant of the correlation (over the samples that enter it), s.
  double memory_s = 5.0;
  /// The estimate stays within [min_s, max_s], s.
  double min_s = 0.0;
  double max_s = 0.040;
  /// The estimate moves at most this fast, s per s of time.
  double max_rate_s_per_s = 0.02;
};

class SensingLatency {
 public:
  /// Candidate lags kept, gyro samples (at 100 Hz 0..630 ms).
  static constexpr int kMaxLags = 64;
  static_assert((kMaxLags & (kMaxLags - 1)) == 0, "the encoder-rate ring is indexed by a mask");
  /// The gyro enters the correlation this many samples late, so that the smallest lags (the
  /// encoders' own age and differentiation make the shift negative) have neighbours on both
  /// sides.
  static constexpr int kGyroDelayCycles = 2;
  /// A VELOCITY_MOVE acts from the boards' next 1 ms cycle: part of L, not of the encoders'
  /// motion, s.
  static constexpr double kUpdatePeriodS = 0.1;
  /// The gyro's bytes arrived this many cycles, on average, before the loop read them.
  static constexpr double kReadWaitCycles = 0.5;
  /// A cycle enters the correlation when the gyro turns faster than this, rad/s (3 deg/s:
  /// four times the MTx's noise at 100 Hz), and the encoders moved.
  static constexpr double kMinRate = 3.0 * 0.017453292519943295;
  /// Samples further apart than this plus a loop period (the IMU silent) restart the
  /// encoders' differences, s.
  static constexpr double kMaxSampleGapS = 0.05;
  /// Normalised correlation at the peak needed to move the estimate.
  static constexpr double kMinCorrelation = 0.5;
  /// Samples in the window (sum of the forgetting weights) needed to move the estimate.
  static constexpr double kMinSamples = 100.0;

  SensingLatency(const SensingLatencyParams& params, double configured_s) noexcept;

  /// The motion history is cleared (histories, correlation); the estimate is kept.
  void reset() noexcept;
  /// Back to the configured latency (and reset()).
  void restart() noexcept;

  /// One loop cycle.
  /// \param[in] J_w         rotational rows of J_TN at the current pose (torso, neck columns).
  /// \param[in] q_TN        torso and neck encoders, rad, robot-part order.
  /// \param[in] q_age_s     age of that sample, s (>= dt: no new sample this cycle).
  /// \param[in] g           bias-free gyro in the root frame, rad/s.
  /// \param[in] gyro_new    g is a new, usable sample.
  /// \param[in] gyro_age_s  how long ago the loop received it, s.
  /// \return a new latency is ready (latency_s()): at most every kUpdatePeriodS.
  bool update(const Eigen::Matrix<double, 3, 6>& J_w, const Eigen::Matrix<double, 6, 1>& q_TN,
              double q_age_s, const Eigen::Vector3d& g, bool gyro_new, double gyro_age_s,
              double dt) noexcept;

  /// The applied estimate, s.
  double latency_s() const noexcept { return estimate_s_; }
  /// What the correlation's peak gives now (before the rate limit), s; the configured latency
  /// until the peak is clear.
  double measured_s() const noexcept { return measured_s_; }
  /// Normalised correlation at the peak.
  double correlation() const noexcept { return peak_correlation_; }
  /// Cycles that entered the correlation since restart().
  std::uint32_t samples() const noexcept { return samples_; }

 private:
  /// The encoders' rotation of this cycle (invalid without a new sample).
  void push_encoder_rate(const Eigen::Matrix<double, 3, 6>& J_w,
                         const Eigen::Matrix<double, 6, 1>& q_TN, double q_age_s, double dt) noexcept;
  /// Accumulates this cycle into C. \return it entered.
  bool correlate(const Eigen::Vector3d& g, double gyro_age_s, double dt) noexcept;
  /// One gyro sample: the encoders' rotation since the last one, and C. \param dt the loop's period.
  void correlate_sample(const Eigen::Matrix<double, 3, 6>& J_w, const Eigen::Matrix<double, 6, 1>& q_TN,
                        double q_age_s, const Eigen::Vector3d& g, double gyro_age_s, double dt) noexcept;
  /// The peak of C in L, s, for samples h apart and the loop's period dt; false while it is not clear.
  bool peak(double h, double dt, double& L) noexcept;
  const Eigen::Vector3d* encoder_rate(int lag) const noexcept;

  SensingLatencyParams params_;
  double configured_s_;
  std::array<Eigen::Vector3d, kMaxLags> e_{};  ///< ring, e_[head_] the newest
  std::array<bool, kMaxLags> e_valid_{};
  int head_ = 0;
  std::array<Eigen::Vector3d, kGyroDelayCycles + 1> g_{};  ///< ring of the gyro
  std::array<bool, kGyroDelayCycles + 1> g_valid_{};
  std::array<double, kGyroDelayCycles + 1> g_age_{};
  int g_head_ = 0;
  std::array<double, kMaxLags> C_{};
  double energy_g_ = 0.0, energy_e_ = 0.0, weight_ = 0.0;
  double offset_sum_ = 0.0;  ///< weighted sum of (e's lag - the gyro sample's age), s
  Eigen::Matrix<double, 6, 1> q_last_ = Eigen::Matrix<double, 6, 1>::Zero();
  double q_last_age_s_ = 0.0;
  double e_lag_s_ = 0.0;  ///< how long before t_k the newest e stands for, s
  bool have_last_ = false;
  double estimate_s_;
  double measured_s_;
  double offered_s_;
  double peak_correlation_ = 0.0;
  double since_offer_s_ = 0.0;
  double since_sample_s_ = 0.0;  ///< loop time since the last gyro sample, s
  PerPeriod lambda_;  ///< the correlations' forgetting factor at the period
  std::uint32_t samples_ = 0;
};

}  // namespace gazestab::est
