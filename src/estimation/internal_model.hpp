// The internal-model estimate (an efference copy of our own commands) behind the fused source
// (the paper's future work, sec. V) and the iFB source's own-motion mode: the gyro's residual
// after removing the rotation our own commands predict, extrapolated over the actuators' latency:
//   y_T(t) = G_T(s) e^{-L s}        r_T                 torso, first order (tau_T); 0 for iFB
// (r_T: the boards' velocity reference, ramping to the commanded q_T_dot at the acceleration the
// command carries, as they do; a step when it carries none)
//   y_N(t) = G_N(s) e^{-(L+Td) s}   q_N_dot_commanded   neck, the identified plant
//   w_hat  = J_TN[3:6, torso] y_T + J_TN[3:6, neck] y_N       (rotational rows, current pose)
//   r      = LPF( R_root_imu w_gyro - w_hat )                  (what our commands do not explain)
//   w      = J_Tw y_T(t + a_N) + r + h_N r' (+ h_N^2/2 r''),
//   v      = J_Tv y_T(t + a_E) + T(r + h_E r' (+ h_E^2/2 r'')),
//   v_own_neck = J_Nv G_N(s) e^{-max(Td - a_E, dt) s} q_N_dot_commanded,
// with G_N(s) = K / (Tw^2 s^2 + 2 zeta Tw s + 1) and G_T(s) = 1 / (tau_T s + 1), L the sensing
// latency (command -> boards -> joint moving -> gyro sample in the loop, minus the joint
// dynamics). The kFF prediction is delayed by L (and passed through the joint response) before
// the subtraction, so self-motion is anticipated and only the unpredicted part (an external push,
// model error) is fed back. Our own neck motion is predicted from our commands, not measured, so
// w is the disturbance only and there is no positive feedback through the neck.
//
// (J_T, J_N: the torso and neck columns of J_TN, rows v and w.) Latency compensation: r is the
// disturbance as it was L ago; the neck's command acts a_N = Td + 2 zeta Tw later (the
// low-frequency group delay of G_N e^{-Td s}), the eyes' a_E later. So the neck cancels r
// extrapolated over h_N = L + a_N (41 ms with the documented plant) and the torso's modelled
// velocity at t + a_N (its first-order response, the command held); the eyes r over h_E = L + a_E
// (26 ms), the torso at t + a_E and the neck's modelled motion at their own action time
// (v_own_neck; its delay is at least the cycle the command has been on the bus, since this
// cycle's command is not known yet). r' is a low-passed difference of r. T(w) is the
// translation of x_fp a rotation w gives: about the torso joints, J_Tv J_Tw^-1 w (an agent
// pushing the body; the default), or about the IMU, w x (x_fp - x_imu) (eq 14; the gyro cannot
// tell which).
//
// Everything is fixed-size (no heap), noexcept; the discretisation is recomputed (bounded work)
// only when dt changes.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>

#include "common/per_period.hpp"
#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"
#include "robot/head_dynamics.hpp"

namespace gazestab::est {

/// Where the unexplained rotation r is taken to happen, for the translation it gives x_fp.
enum class DisturbancePivot : std::uint8_t {
  torso,  ///< at the torso joints: J_Tv J_Tw^-1 r (falls back to imu near a torso singularity)
  imu,    ///< about the IMU, eq 14: r x (x_fp - x_imu)
};
/// Names of DisturbancePivot, by value (settings, docs).
inline constexpr std::array<std::string_view, 2> kDisturbancePivotNames{"torso", "imu"};

struct InternalModelParams {
  // Units as below; the settings' keys, units, ranges and defaults: settings schema,
  // [estimation] model_* (src/app/settings_schema.cpp). These C++ defaults are the head's
  // documented responses (robot/head_dynamics.hpp).
  /// Sensing latency L, s: from a joint velocity command reaching the boards to the gyro sample
  /// the loop uses reflecting it, excluding the joint's own dynamics. 0.005 s = 1 ms (the
  /// boards apply a VELOCITY_MOVE from their next 1 ms cycle) + 0.3 ms MTx processing + 3.7 ms
  /// serial time of a 43-byte frame at 115200 baud: the fixed part of the path. The sample hold
  /// (0..10 ms at 100 Hz) is left out on purpose: an over-estimate makes the model subtract our
  /// own neck's rotation too late, and that error feeds back through the neck (the margins
  /// measured: docs/results.md, section "Design measurements behind the defaults").
  double sensing_latency_s = 0.005;
  /// Torso response to its velocity commands, first order, time constant, s (values below
  /// 0.1 ms are taken as 0.1 ms, i.e. practically a pure delay).
  double torso_time_constant_s = kTorsoResponseTimeConstantS;
  /// Neck plant G_N(s) = K e^{-Td s} / (Tw^2 s^2 + 2 zeta Tw s + 1): gain K, (rad/s)/(rad/s);
  /// natural period Tw, s; damping zeta; dead time Td, s (if an identification already includes
  /// the gyro's latency, lower sensing_latency_s accordingly).
  double neck_gain = kNeckResponse.gain;
  double neck_natural_period_s = kNeckResponse.natural_period_s;
  double neck_damping = kNeckResponse.damping;
  double neck_dead_time_s = kNeckResponse.dead_time_s;
  /// Corner of a first-order low-pass on the residual, Hz; <= 0 disables it. The neck's natural
  /// frequency 1/(2 pi Tw): the neck cannot follow the residual above it (and its resonance
  /// would amplify the gyro noise there), while an external push (0.2..2 Hz) passes with a
  /// little extra lag.
  double residual_cutoff_hz = 10.0;
  /// The eyes' plant, assumed (nothing identified is published): second order, gain K, natural
  /// period Tw, s; damping; dead time Td, s. Their latency a_E and gain are used.
  double eye_gain = kEyeResponse.gain;  ///< K, (rad/s)/(rad/s): only the commands' scaling uses it
  double eye_natural_period_s = kEyeResponse.natural_period_s;
  double eye_damping = kEyeResponse.damping;
  double eye_dead_time_s = kEyeResponse.dead_time_s;
  /// Extrapolate the residual over the actuators' latency (h_N, h_E above).
  bool latency_compensation = true;
  /// Time constant of the low-pass on the residual's difference r', s (the gyro's noise per
  /// sample becomes a large rate noise without it).
  double rate_time_constant_s = 0.02;
  /// Add h^2/2 r'' (the residual's curvature, its rate's rate through the same low-pass) to the
  /// extrapolation while that has predicted the residual better than the line over the last
  /// second (checked one neck horizon after each prediction). Off by default: it lifts a
  /// matched model's Exp B but costs a mismatched one more (docs/results.md, issue 16).
  bool residual_curvature = false;
  DisturbancePivot disturbance_pivot = DisturbancePivot::torso;

  /// Latency of a joint's velocity response K e^{-Td s}/(Tw^2 s^2 + 2 zeta Tw s + 1) at low
  /// frequency (its group delay at 0 Hz), s.
  static constexpr double actuation_latency_s(double dead_time_s, double natural_period_s,
                                              double damping) noexcept {
    return dead_time_s + 2.0 * damping * natural_period_s;
  }
  double neck_latency_s() const noexcept {
    return actuation_latency_s(neck_dead_time_s, neck_natural_period_s, neck_damping);
  }
  double eye_latency_s() const noexcept {
    return actuation_latency_s(eye_dead_time_s, eye_natural_period_s, eye_damping);
  }
  /// h_N, h_E: 0 without latency compensation.
  double neck_horizon_s() const noexcept {
    return latency_compensation ? sensing_latency_s + neck_latency_s() : 0.0;
  }
  double eye_horizon_s() const noexcept {
    return latency_compensation ? sensing_latency_s + eye_latency_s() : 0.0;
  }
};

/// The velocity response of three joints sharing one model, y = G(s) e^{-D s} u, sampled at
/// the loop period. u is piecewise constant over a cycle (the command of a cycle holds until
/// the next), so the discretisation is exact (zero-order hold with a fractional delay, the
/// modified z-transform): with D = n dt + f, 0 <= f < dt, and the input u_k starting at t_k,
///   x(t_k - D) = Phi x(t_{k-1} - D) + Gamma1 u_{k-n-2} + Gamma0 u_{k-n-1},
///   Phi = e^{A dt}, Gamma0 = int_0^{dt-f} e^{A s} ds B, Gamma1 = e^{A (dt-f)} int_0^f e^{A s} ds B.
/// State per joint x = [y, y'] (second order: A = [[0, 1], [-wn^2, -2 zeta wn]], B = [0, K wn^2],
/// wn = 1/Tw) or [y, 0] (first order: A = [[-1/tau, 0], [0, -1]], B = [K/tau, 0]).
class JointResponseModel {
 public:
  /// Input history kept, cycles: the delay is clamped to (kMaxInputs - 3) dt (253 ms at 1 kHz;
  /// 6 KB per model).
  static constexpr int kMaxInputs = 256;
  static_assert((kMaxInputs & (kMaxInputs - 1)) == 0, "the input ring is indexed by a mask");

  static JointResponseModel second_order(double gain, double natural_period_s, double damping,
                                         double delay_s) noexcept;
  static JointResponseModel first_order(double gain, double time_constant_s,
                                        double delay_s) noexcept;

  /// Re-parametrizes a second-order model at run time (bounded work, no heap): state and input
  /// history are kept, the new response applies from the next step().
  void set_second_order(double gain, double natural_period_s, double damping,
                        double delay_s) noexcept;
  /// Changes the delay alone at run time (state and input history kept).
  void set_delay(double delay_s) noexcept;

  /// The input handed to step() started this many cycles before the call (0: it starts now; 1:
  /// it is the previous cycle's command, already on the bus for a cycle). The delay used is
  /// then max(0, delay - age dt).
  void set_input_age_cycles(int cycles) noexcept;

  /// At rest: state and input history zero.
  void reset() noexcept;
  /// One loop cycle: `u` is the input that starts now (held for dt), rad/s. Non-finite
  /// components count as 0; dt <= 0 or non-finite changes nothing. \return y at this cycle.
  const Eigen::Vector3d& step(const Eigen::Vector3d& u, double dt) noexcept;
  /// The modelled velocities at the last step, rad/s.
  const Eigen::Vector3d& velocity() const noexcept { return y_; }
  /// The integral of the modelled velocities over the last step (exact: from x' = A x + B u,
  /// int x = A^-1 (x_k - x_{k-1} - B int u)), rad. Computed when asked (most models never
  /// are), from the model as it is: ask before re-parametrizing it (set_*).
  Eigen::Vector3d displacement() const noexcept;
  /// Whole cycles n of the delay used for the last dt, and the fraction f, s.
  int delay_cycles() const noexcept { return n_; }
  double delay_fraction_s() const noexcept { return f_; }
  /// The state (column per joint) after the last step, and before it.
  const Eigen::Matrix<double, 2, 3>& state() const noexcept { return x_; }
  const Eigen::Matrix<double, 2, 3>& state_before_step() const noexcept { return x_prev_; }
  /// The delayed input of the last step: u_{k-n-2} over its first f (lag 2), u_{k-n-1} over the
  /// rest (lag 1).
  const Eigen::Vector3d& delayed_input(int lag) const noexcept {
    return u_[static_cast<std::size_t>(head_ - n_ - lag) & static_cast<std::size_t>(kMaxInputs - 1)];
  }

 private:
  void discretize(double dt) noexcept;

  Eigen::Matrix2d A_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d B_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d A_inv_ = Eigen::Matrix2d::Zero();
  double delay_s_ = 0.0;
  int input_age_cycles_ = 0;
  double dt_ = 0.0;  ///< the discretisation's dt (0: not discretised yet)
  Eigen::Matrix2d Phi_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d Gamma0_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d Gamma1_ = Eigen::Vector2d::Zero();
  int n_ = 0;
  double f_ = 0.0;
  Eigen::Matrix<double, 2, 3> x_ = Eigen::Matrix<double, 2, 3>::Zero();  ///< column per joint
  Eigen::Matrix<double, 2, 3> x_prev_ = Eigen::Matrix<double, 2, 3>::Zero();  ///< before the last step
  Eigen::Vector3d y_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, kMaxInputs> u_{};  ///< ring, u_[head_] the newest
  int head_ = 0;
  double last_dt_ = 0.0;  ///< of the last step (0: none since reset)
};

/// The derivative in its delay D of a second-order JointResponseModel's displacement over each
/// step, with the state's sensitivity S = dx/dD carried from step to step: with D = n dt + f,
///   S_k = Phi S_{k-1} + e^{A (dt-f)} B (u_{k-n-2} - u_{k-n-1})   (dGamma1/df = -dGamma0/df),
///   d displacement / dD = A^-1 (S_k - S_{k-1} - B (u_{k-n-2} - u_{k-n-1})).
/// Not -(y_k - y_{k-1}): that holds only for a model whose delay has not changed for a while;
/// re-discretized at a new delay, the model keeps its state and reads other inputs, and its
/// output is then no time shift of any, for a few time constants after.
class DelaySensitivity {
 public:
  /// The model's A and B, Phi = e^{A dt} and Phi_rest = e^{A (dt - f)} of its discretization.
  void discretize(const Eigen::Matrix2d& A, const Eigen::Vector2d& B, const Eigen::Matrix2d& Phi,
                  const Eigen::Matrix2d& Phi_rest) noexcept;
  void reset() noexcept { S_.setZero(); }
  /// After the model's step: the derivative of its displacement over that step in D, rad/s.
  Eigen::Vector3d step(const JointResponseModel& model) noexcept;

 private:
  Eigen::Matrix<double, 2, 3> S_ = Eigen::Matrix<double, 2, 3>::Zero();  ///< column per joint
  Eigen::Matrix2d Phi_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d delayed_B_ = Eigen::Vector2d::Zero();  ///< e^{A (dt - f)} B
  Eigen::Vector2d B_ = Eigen::Vector2d::Zero();
  Eigen::RowVector2d A_inv_row0_ = Eigen::RowVector2d::Zero();
};

class InternalModelEstimator {
 public:
  explicit InternalModelEstimator(const InternalModelParams& params = {}) noexcept;

  /// Back to rest: the models' states and input histories and the residual filters are cleared.
  void reset() noexcept;

  /// The once-per-cycle step of the efference copy: the joint models take this cycle's
  /// commands. Call it exactly once per cycle, whether or not the estimate is read, so the
  /// models stay aligned with the commands in flight.
  /// \param[in] q_T_dot            torso velocities commanded this cycle, rad/s, robot-part order
  ///                               (zero for a model without feed-forward).
  /// \param[in] q_N_dot_commanded  our neck command of the previous cycle (the one the boards
  ///                               are executing now), rad/s, robot-part order.
  /// \param[in] q_T_ddot_ramp      the acceleration the torso boards ramp to q_T_dot with,
  ///                               rad/s^2 (the commands' own); 0 (or not finite) = a step.
  void step(const Eigen::Vector3d& q_T_dot, const Eigen::Vector3d& q_N_dot_commanded, double dt,
            const Eigen::Vector3d& q_T_ddot_ramp = Eigen::Vector3d::Zero()) noexcept;

  /// After step(): the residual r of this cycle's gyro sample (the rotation our commands do not
  /// explain) through its filters. A cycle without a new sample keeps the residual of the last
  /// one and extrapolates it over the time since: a loop faster than the IMU would otherwise
  /// read the held sample against a model that moved on (a sawtooth in r and its rate).
  /// \param[in] data      kinematics of the current pose.
  /// \param[in] w_S       bias-free gyro, rad/s, sensor frame.
  /// \param[in] gyro_new  w_S is a sample the loop has not observed before.
  void observe(const kin::HeadKinematicsData& data, const Eigen::Vector3d& w_S, bool gyro_new,
               double dt) noexcept;

  /// Re-parametrizes the neck's plant at run time (model adaptation): the neck's models keep
  /// their state and input history, the latencies and horizons follow. Bounded work, no heap.
  void set_neck_response(const SecondOrderResponse& neck) noexcept;
  /// Changes the sensing latency L at run time (latency adaptation): the torso's and the neck's
  /// delayed models keep their state and input history, the horizons follow.
  void set_sensing_latency(double latency_s) noexcept;

  /// A cycle without a gyro sample (the IMU stale, a source without the gyro, bad kinematics):
  /// r, r' and their filters restart, so estimate() is the model's prediction alone.
  void clear_residual() noexcept;

  /// The estimate from the models' state and the residual.
  /// \param[in]  data        kinematics of the current pose.
  /// \param[in]  kin_status  when not ok, the lever-arm term is dropped (v = v_kff).
  /// \param[out] x_fp_dot    disturbance [v; w] (extrapolated, see above), v_own_neck and
  ///                         w_at_eyes (J_Tw y_T(t + a_E) + r + h_E r' + J_Nw of v_own_neck's neck);
  ///                         includes_own_neck_motion = false, has_own_neck_translation = true.
  void estimate(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                FixationVelocity& x_fp_dot) const noexcept;

  /// The (filtered) gyro rotation left unexplained at the last observe(), rad/s, root frame.
  const Eigen::Vector3d& residual() const noexcept { return w_res_; }
  /// Its rate r', rad/s^2 (0 without latency compensation).
  const Eigen::Vector3d& residual_rate() const noexcept { return w_res_rate_; }
  /// 1 while the curvature term extrapolates the residual (residual_curvature), else 0.
  double curvature_gain() const noexcept;
  const JointResponseModel& torso_model() const noexcept { return torso_; }
  const JointResponseModel& neck_model() const noexcept { return neck_; }
  /// The torso's velocity now (no sensing latency), the start of its extrapolation.
  const JointResponseModel& torso_now_model() const noexcept { return torso_now_; }
  const InternalModelParams& params() const noexcept { return params_; }

  /// Scales the latency horizons h_N, h_E of the residual's extrapolation from the next
  /// estimate() on (the stability guard's run-time switch: 0 = no latency compensation of the
  /// residual, 1 = the configured horizons; clamped to [0, 1], non-finite = 0). The torso's
  /// feed-forward and the rate filter keep running; reset() keeps the scale.
  void set_horizon_scale(double scale) noexcept;
  /// The residual's low-pass corner (Hz, <= 0: off) and its rate's time constant (s, > 0) from
  /// the next observe() on (a source switch: iFB and fused may filter differently); a
  /// non-finite value keeps the current one.
  void set_residual_filters(double cutoff_hz, double rate_time_constant_s) noexcept;
  double horizon_scale() const noexcept { return horizon_scale_; }

 private:
  void filter_residual(const Eigen::Vector3d& raw, double dt) noexcept;
  /// Scores the extrapolations made a neck horizon ago against the residual now.
  void judge_curvature(double dt) noexcept;
  /// The torso's modelled velocity `latency_s` from now (its first-order response decayed by
  /// `decay` = torso_decay(latency_s)) while the boards' reference ramps on to the command; the
  /// command itself without latency compensation, rad/s.
  void torso_at_action(double latency_s, double decay, Eigen::Vector3d& y) const noexcept;
  /// The boards' reference over the next dt: its mean (the models' input) and its value at the
  /// end (torso_reference_), from torso_reference_now_.
  Eigen::Vector3d advance_torso_reference(double dt) noexcept;
  /// e^{-latency / tau_T}: what is left of the torso's response after latency_s.
  double torso_decay(double latency_s) const noexcept;
  /// tau_T, s (at least 0.1 ms).
  double torso_time_constant() const noexcept;
  /// T(w) above.
  void disturbance_translation(const kin::HeadKinematicsData& data, const Eigen::Vector3d& w,
                               Eigen::Vector3d& v) const noexcept;

  /// The torso's rotation axes (unit columns of J_Tw) span less than this volume: singular.
  static constexpr double kMinTorsoAxesDeterminant = 0.1;

  InternalModelParams params_;
  JointResponseModel torso_;
  JointResponseModel torso_now_;
  JointResponseModel neck_;
  /// The neck's velocity when this cycle's eye commands take effect (delay max(Td - a_E, dt)).
  JointResponseModel neck_at_eyes_;
  Eigen::Vector3d q_T_dot_ = Eigen::Vector3d::Zero();  ///< the torso command of the last step
  Eigen::Vector3d q_T_ddot_ramp_ = Eigen::Vector3d::Zero();  ///< its ramp, rad/s^2 (0: a step)
  Eigen::Vector3d torso_reference_now_ = Eigen::Vector3d::Zero();  ///< the boards' reference now
  Eigen::Vector3d torso_reference_ = Eigen::Vector3d::Zero();      ///< and a cycle later
  Eigen::Vector3d w_res_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_res_prev_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_res_rate_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_res_curvature_ = Eigen::Vector3d::Zero();  ///< r'', the rate's low-passed rate
  /// The residual's extrapolations are judged against the residual one neck horizon later.
  struct PastResidual {
    Eigen::Vector3d r, rate, curvature;
  };
  static constexpr int kPastResiduals = 32;  ///< cycles kept: the horizon is clamped below it
  std::array<PastResidual, kPastResiduals> past_{};
  int past_head_ = 0;
  int past_count_ = 0;
  double linear_error_ = 0.0;  ///< low-passed |r - (r + h r')_{h ago}|^2
  double curved_error_ = 0.0;  ///< the same with h^2/2 r'' added
  /// Over about this long, the window of the judgement.
  static constexpr double kCurvatureJudgeTimeConstantS = 1.0;
  double since_observation_s_ = 0.0;  ///< time since the residual's last sample, s
  bool residual_started_ = false;  ///< w_res_prev_ holds a residual of the previous observe()
  double horizon_scale_ = 1.0;
  double torso_decay_neck_ = 0.0;  ///< torso_decay(neck_latency_s()), with the neck's plant
  double torso_decay_eyes_ = 0.0;  ///< torso_decay(eye_latency_s())
  PerPeriod residual_alpha_;       ///< the residual low-pass's step factor at the period
};

}  // namespace gazestab::est
