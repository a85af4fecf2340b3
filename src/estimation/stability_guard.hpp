// The stability guard: whatever the internal model, the head must never shake itself. A model
// that is wrong enough (a neck natural period 30 % off, a dead time 10 ms short) turns the
// latency-compensated residual feedback of iFB / fused into a limit cycle: the neck's commanded
// velocity zig-zags at the acceleration limit, 12-34 reversals a second (gazestab-slip, Exp A and
// B). A disturbance the neck follows (a push is 0.2..2 Hz; the torso's waypoints reverse every
// few seconds) reverses at most 3 times in half a second with the same swing.
//
// The monitor, per neck joint, on the command u the boards execute: a reversal is u turning back
// by at least the swing S from its extreme since the previous reversal (a zig-zag of amplitude S:
// noise smaller than S never counts, and a slow ramp counts once). R reversals of one joint
// within the window W are a limit cycle: the guard trips, and the internal model's latency
// horizons h_N, h_E are scaled to 0 (robust mode: the residual fed back as it is, without its
// extrapolation; stable for each model error above, whose limit cycles die out within 0.3 s).
// After retry_after_s in robust mode it retries with the horizon scaled by
// kRetryHorizonFactor^retries (0.25, 0.0625, ...), never back to one that tripped, and watched
// with half the swing; a trip after max_retries retries keeps the robust mode for good. The
// robust mode is watched too (from a window after the trip, when the tripped limit cycle has
// died out): a plant far enough from the model (e.g. 20 ms more IMU latency and its neck 25 %
// slower) shakes the head even without extrapolation, and a trip there opens the loop for good
// (the estimator then runs its IMU fall-back source: kFF, or nothing). "For good" is for the
// model that tripped: a trip whose sensing latency the latency estimate has since left by
// kRearmLatencyS, settled, retries at once from any of these states (the estimate has only the
// configured latency to offer for its first second of motion, and the spread's IMUs are up to
// 20 ms late: Exp B's worst spread seeds tripped twice within 1.2 s and ended open-loop).
//
// Fixed size, no heap, noexcept.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>

namespace gazestab::est {

/// Settings keys, units, ranges and defaults: settings schema, [estimation] guard*.
struct StabilityGuardParams {
  bool enabled = true;
  /// Swing S of the neck command that makes a reversal, rad/s (20 deg/s).
  double swing_rad_s = 0.3490658503988659;
  /// Reversals R of one neck joint within the window that make a limit cycle (2..kMaxReversals).
  int reversals = 5;
  /// Window W, s.
  double window_s = 0.5;
  /// Time in robust mode after a trip before a retry, s.
  double retry_after_s = 10.0;
  /// Retries, each with a shorter horizon, before the robust mode stays.
  int max_retries = 2;
};

enum class GuardState : std::uint8_t {
  off,          ///< disabled (so with a source that never feeds the residual back)
  watching,     ///< the horizon at horizon_scale, the monitor armed
  fallen_back,  ///< robust mode (horizon 0) until the retry
  locked,       ///< robust mode for good: the retries tripped too
  open_loop,    ///< the robust mode tripped too: the residual is no longer fed back, for good
};
/// Names of GuardState, by value (log lines).
inline constexpr std::array<std::string_view, 5> kGuardStateNames{"off", "watching", "fallen back",
                                                                  "locked", "open loop"};
const char* to_string(GuardState state) noexcept;

/// What the loop logs (trivially copyable; counters monotonic until reset()).
struct GuardStatus {
  GuardState state = GuardState::off;
  std::uint32_t trips = 0;    ///< limit cycles detected
  std::uint32_t retries = 0;  ///< returns from the robust mode with a shorter horizon
  std::uint32_t rearms = 0;   ///< of the retries, those made early for a moved latency
  double horizon_scale = 1.0;  ///< factor on the internal model's latency horizons now
};

class StabilityGuard {
 public:
  /// Reversal times kept per joint: the most R can be.
  static constexpr int kMaxReversals = 16;
  /// A retry is on probation: the swing that makes a reversal is this fraction of S. The model
  /// is known to be wrong, and a marginal horizon grows its limit cycle slowly (a model Tw 30 %
  /// long at x0.25 with the MTx's sample phase of seed 1: over 7 s before it reaches S).
  static constexpr double kProbationSwingFactor = 0.5;
  /// Horizon factor per retry: the k-th retry runs at kRetryHorizonFactor^k. 0.25 rather than
  /// 0.5: with a model Tw 30 % long, x0.5 grows a new limit cycle within 3.5 s and x0.25 does not
  /// (Exp A iFB neck+eyes 69 % against 63 % with 0.5, mean of seeds 1-5).
  static constexpr double kRetryHorizonFactor = 0.25;

  /// A trip judges the model it happened with: once the model's sensing latency has settled at
  /// least this far from the latency at the last trip, the guard retries at once (the next
  /// horizon, whatever its state, the open loop too) instead of after retry_after_s, s.
  static constexpr double kRearmLatencyS = 0.003;
  /// Early retries for a moved latency, at most.
  static constexpr int kMaxRearms = 2;

  explicit StabilityGuard(const StabilityGuardParams& params = {}) noexcept;

  /// Back to the full horizon, counters zero, no history.
  void reset() noexcept;

  /// One cycle in which the residual is fed back. \param[in] u  the neck command the boards
  /// execute, rad/s (non-finite components are skipped). \param[in] dt  s (<= 0 changes nothing).
  /// \return status().horizon_scale, the internal model's horizon factor from this cycle on.
  double update(const Eigen::Vector3d& u, double dt) noexcept;

  const GuardStatus& status() const noexcept { return status_; }
  const StabilityGuardParams& params() const noexcept { return params_; }

  /// Forgets the zig-zags and the reversal times, keeping the state and the counters: after a
  /// new horizon, and when the motion history restarts (a safe stretch, a gap in the feedback),
  /// so a command before the gap is never taken for half of a reversal after it.
  void clear_history() noexcept;

  /// The internal model's sensing latency from now on, s; \p settled: the latency estimate has
  /// reached what its correlation measures (it no longer moves at its rate limit). A settled
  /// latency kRearmLatencyS or more from the last trip's retries a tripped guard at once.
  void set_model_latency(double latency_s, bool settled) noexcept;

 private:
  /// Zig-zag of joint i. \return a reversal of at least the swing happened at this sample.
  bool reversed(int i, double u) noexcept;
  /// Records joint i's reversal now. \return R of them within the window.
  bool limit_cycle(int i) noexcept;
  /// Any joint's command \p u completes a limit cycle at this sample.
  bool detects_limit_cycle(const Eigen::Vector3d& u) noexcept;
  void trip() noexcept;
  void open_loop() noexcept;
  void retry() noexcept;
  /// S now, rad/s (smaller on probation, i.e. while watching a retry).
  double swing_rad_s() const noexcept;

  StabilityGuardParams params_;
  GuardStatus status_{};
  double t_s_ = 0.0;            ///< time the guard has run, s
  double fallen_back_at_s_ = 0.0;
  double latency_s_ = 0.0;       ///< the model's sensing latency now, s
  double trip_latency_s_ = 0.0;  ///< and at the last trip, s
  std::array<std::int8_t, 3> direction_{};  ///< +1 rising, -1 falling, 0 not yet known
  Eigen::Vector3d high_ = Eigen::Vector3d::Zero();  ///< extremes since the last reversal
  Eigen::Vector3d low_ = Eigen::Vector3d::Zero();
  std::array<bool, 3> started_{};
  std::array<std::array<double, kMaxReversals>, 3> reversal_s_{};  ///< rings of reversal times
  std::array<int, 3> count_{};  ///< reversals recorded per joint (saturates at kMaxReversals)
  std::array<int, 3> newest_{};
};

}  // namespace gazestab::est
