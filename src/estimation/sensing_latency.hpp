// Online estimate of the sensing latency L (the gyro's lag, as the loop reads it, behind the
// joints' motion; InternalModelParams::sensing_latency_s) by cross-correlation, model-free, one
// entry k per gyro sample, on the IMU's own time base (the samples h apart, whatever the loop's
// period: a 250 Hz loop reads the 100 Hz samples 8 and 12 ms apart by turns):
//   tau_k                                          the sample's own time (SampleClock, locked to
//                                                  the reads r_k), h its period
//   g_k = R_root_imu w_S                           the bias-free gyro in the root frame, rad/s
//   e_k = J_TN[3:6] (q_TN(tau_k - d) - q_TN(tau_{k-1} - d)) / h   the encoders' rotation, their
//                                                  samples interpolated at the gyro's times
//   C(j) = sum_k lambda^(age) g_{k-D} . e_{k-j},   j = 0 .. lags-1,   lambda = exp(-h / memory)
// d is the most the gyro's time has led the newest encoder sample, at most h (so e is
// interpolated, never extrapolated). The peak j* of C, refined by a parabola through C(j*-1),
// C(j*), C(j*+1), is the gyro's lag behind e in samples; e_k stands for the motion at
// tau_k - d - h/2 and the joints move 1 ms (the boards' cycle) after a command reaches them, so
//   L = (j* + delta - D) h + d + h/2 + mean(r - tau) + 1 ms - h/2,
// the last term the convention of model_sensing_latency_ms and of `gazestab identify`: the
// gyro's age counts from the loop's read r, less half the samples' period h (not the loop's: at
// 100 Hz they are the same; with dt/2 a 250 Hz loop was given 3 ms more than the model wants,
// Exp B and C neck+eyes 0.4-0.6 points lower; with the whole read in, measured at 100 Hz, Exp B
// and C lose 1-2 points on the nominal plant). Per sample on the sample's own time, not per
// cycle: a 200 Hz loop holding the 100 Hz sample every other cycle biased L by 2-3 ms, and lags
// counted in arrivals 8 and 12 ms apart smeared C.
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

/// The times of samples made on a uniform clock and read late by up to a loop period: an
/// alpha-beta tracker (a second-order phase lock) on the reads, so the times are uniform and
/// follow the IMU's clock against the loop's. It starts as the least-squares line through the
/// reads (growing-memory gains) until those fall to the fixed ones. A read missed between two is
/// a period skipped.
class SampleClock {
 public:
  /// Fixed gains of the phase and of the period per sample: poles 0.94 and 0.96 (real), the
  /// alternating 8/12 ms reads of a 250 Hz loop left in the times as +-0.1 ms.
  static constexpr double kPhaseGain = 0.1;
  static constexpr double kPeriodGain = 0.0025;

  /// Forgets the phase (a gap), keeps the period.
  void restart() noexcept { started_ = false; }
  /// Forgets the period too.
  void reset() noexcept {
    started_ = false;
    period_s_ = 0.0;
    reads_ = 0;
  }
  /// A sample read at r, s. \return its time is known: period_s() > 0.
  bool tick(double r) noexcept;
  /// The last sample's time, s (its read, before a period is known).
  double time_s() const noexcept { return time_s_; }
  /// The samples' period, s; 0 until known.
  double period_s() const noexcept { return period_s_; }
  bool started() const noexcept { return started_; }

 private:
  /// Reads counted for the growing-memory gains (no further than where they reach the fixed).
  static constexpr int kMaxReads = 1000;
  double time_s_ = 0.0;
  double period_s_ = 0.0;
  int reads_ = 0;
  bool started_ = false;
};

class SensingLatency {
 public:
  /// Candidate lags kept, gyro samples (at 100 Hz 0..630 ms).
  static constexpr int kMaxLags = 64;
  static_assert((kMaxLags & (kMaxLags - 1)) == 0, "the encoder-rate ring is indexed by a mask");
  /// Encoder samples kept to interpolate at the gyro's times (at a 250 Hz loop 64 ms).
  static constexpr int kEncoderSamples = 16;
  /// The gyro enters the correlation this many samples late, so that the smallest lags (the
  /// encoders' own age and differentiation make the shift negative) have neighbours on both
  /// sides.
  static constexpr int kGyroDelayCycles = 2;
  /// A VELOCITY_MOVE acts from the boards' next 1 ms cycle: part of L, not of the encoders'
  /// motion, s.
  static constexpr double kUpdatePeriodS = 0.1;
  /// L is counted to this fraction of the samples' period h before the read.
  static constexpr double kSampleHoldFraction = 0.5;
  /// A cycle enters the correlation when the gyro turns faster than this, rad/s (3 deg/s:
  /// four times the MTx's noise at 100 Hz), and the encoders moved.
  static constexpr double kMinRate = 3.0 * 0.017453292519943295;
  /// Samples further apart than this plus a loop period (the IMU silent) restart the
  /// encoders' differences and the samples' clock, s.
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
  /// The estimate has reached the correlation's clear peak (it no longer moves at its rate
  /// limit); false from restart() until then.
  bool settled() const noexcept { return settled_; }
  /// Normalised correlation at the peak.
  double correlation() const noexcept { return peak_correlation_; }
  /// Cycles that entered the correlation since restart().
  std::uint32_t samples() const noexcept { return samples_; }

 private:
  using JointPositions = Eigen::Matrix<double, 6, 1>;
  /// Keeps this cycle's encoder sample if it is new.
  void push_encoder_sample(const JointPositions& q_TN, double q_age_s, double dt) noexcept;
  /// The encoders at time x (local clock), interpolated. \return x is within the samples kept.
  bool encoder_at(double x, JointPositions& q) const noexcept;
  /// The encoders' rotation up to the gyro sample's time tau (invalid without one).
  void push_encoder_rate(const Eigen::Matrix<double, 3, 6>& J_w, double tau, double h) noexcept;
  /// Accumulates this sample into C. \return it entered.
  bool correlate(const Eigen::Vector3d& g, double g_offset_s, double h) noexcept;
  /// One gyro sample: the encoders' rotation since the last one, and C. \param dt the loop's period.
  void correlate_sample(const Eigen::Matrix<double, 3, 6>& J_w, const Eigen::Vector3d& g,
                        double gyro_age_s, double dt) noexcept;
  /// The peak of C in L, s, for samples h apart; false while it is not clear.
  bool peak(double h, double& L) noexcept;
  const Eigen::Vector3d* encoder_rate(int lag) const noexcept;

  SensingLatencyParams params_;
  double configured_s_;
  std::array<Eigen::Vector3d, kMaxLags> e_{};  ///< ring, e_[head_] the newest
  std::array<bool, kMaxLags> e_valid_{};
  int head_ = 0;
  std::array<Eigen::Vector3d, kGyroDelayCycles + 1> g_{};  ///< ring of the gyro
  std::array<bool, kGyroDelayCycles + 1> g_valid_{};
  std::array<double, kGyroDelayCycles + 1> g_offset_{};  ///< its read less its time, r - tau, s
  int g_head_ = 0;
  std::array<double, kMaxLags> C_{};
  double energy_g_ = 0.0, energy_e_ = 0.0, weight_ = 0.0;
  double offset_sum_ = 0.0;  ///< weighted sum of (tau_k - e_k's time) + (r - tau) of g_{k-D}, s
  std::array<JointPositions, kEncoderSamples> q_{};  ///< encoder samples, q_[q_head_] the newest
  std::array<double, kEncoderSamples> q_time_{};     ///< their times, local clock, s
  int q_head_ = 0;
  int q_count_ = 0;
  JointPositions q_last_ = JointPositions::Zero();  ///< the encoders at the last gyro sample's x
  double x_last_ = 0.0;
  double lead_s_ = 0.0;   ///< d: the most the gyro's time led the newest encoder sample (<= h), s
  double e_lag_s_ = 0.0;  ///< how long before tau_k the newest e stands for, s
  bool have_last_ = false;
  SampleClock clock_;
  double now_s_ = 0.0;  ///< local clock: loop time since reset(), s
  double estimate_s_;
  double measured_s_;
  double offered_s_;
  double peak_correlation_ = 0.0;
  bool settled_ = false;
  double since_offer_s_ = 0.0;
  PerPeriod lambda_;  ///< the correlations' forgetting factor at the period
  std::uint32_t samples_ = 0;
};

}  // namespace gazestab::est
