// Fitting a torso joint's response to the VELOCITY_MOVEs its own host sends, recorded passively
// (the commands sniffed on the bus at their receive times, the encoders at theirs). The model is
// the internal model's (estimation/internal_model.hpp): from Td after a command is received the
// board's reference ramps to it at the command's acceleration (lti::ramp_mean; 0 = a step), and
// the joint's velocity follows the reference through K / (tau s + 1); position p = p0 + int y dt.
// Integrated on the response fit's grid (kGridStepS), each command taking effect at its exact
// time within a step, so the output is continuous in Td. Fitted by Levenberg-Marquardt (K and p0
// enter linearly: their Jacobian columns are exact; tau and Td by central differences) from a
// scan of Td; the 95 % half-widths as response_fit.hpp's. Offline code: it allocates.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "identification/joint_identification.hpp"

namespace gazestab::ident {

/// A VELOCITY_MOVE as received: when, the velocity (rad/s) and its ramp's acceleration (rad/s^2).
struct TorsoCommand {
  double t_s = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
};

struct TorsoRecord {
  std::vector<TorsoCommand> command;  ///< sorted by time; each holds until the next
  std::vector<TimedValue> position;   ///< encoder, rad, in [t_begin_s, t_end_s]
  /// The joint moves steadily at the command in force here (held long enough to settle).
  double t_begin_s = 0.0;
  double t_end_s = 0.0;
};

/// K, tau (s), Td (s: from the command's receive time to the reference's start, the board's
/// cycle and its steps included: TorsoBounds).
struct TorsoParams {
  double gain = 1.0;
  double time_constant_s = 0.05;
  double dead_time_s = 0.001;

  Eigen::Vector3d as_vector() const noexcept { return {gain, time_constant_s, dead_time_s}; }
  static TorsoParams from_vector(const Eigen::Vector3d& a) noexcept { return {a(0), a(1), a(2)}; }
};

/// The delay may fit below zero: the boards' reference steps once a millisecond, on average the
/// continuous ramp half a millisecond earlier (a command acting at the boards' next cycle,
/// 0-1 ms after its receipt, fits -0.5..0.5 ms).
struct TorsoBounds {
  TorsoParams min{0.5, 0.002, -0.002};
  TorsoParams max{2.0, 0.5, 0.05};
};

struct TorsoFit {
  TorsoParams params;
  TorsoParams half_width_95;
  double offset = 0.0;  ///< p0, rad
  double residual_rms = 0.0;
  double signal_rms = 0.0;  ///< rms of (measured - p0)
  double residual_correlation = 0.0;
  std::size_t samples = 0;
  int iterations = 0;
  bool converged = false;
  double relative_residual() const noexcept { return signal_rms > 0.0 ? residual_rms / signal_rms : 1.0; }
};

/// The first time the command has held one value for settle_s (from its first receive time);
/// t_end_s when it never does.
double settled_start(const std::vector<TorsoCommand>& command, double settle_s, double t_end_s);

/// The model's position at each of record.position's times.
std::vector<double> simulate_torso(const TorsoRecord& record, const TorsoParams& p, double offset);

/// Throws std::invalid_argument when the record cannot be fitted (an empty window, too few samples).
TorsoFit fit_torso(const TorsoRecord& record, const TorsoParams& start, const TorsoBounds& bounds = {});

struct TorsoJointIdentification {
  int command_steps = 0;  ///< changes of the command of at least kMinStepRadS
  bool excited = false;   ///< enough of them to fit (else `fit` is empty)
  TorsoFit fit;
  double commanded_travel = 0.0;  ///< sum of |command| dt from t_begin_s, rad
  double measured_travel = 0.0;   ///< sum of |encoder steps|, rad
};

/// A command step this large (5 deg/s) shows the ramp and the first-order response above the
/// encoders' quantisation; kMinSteps of them (two moves, each started and stopped) excite a joint.
inline constexpr double kMinStepRadS = 5.0 * 3.14159265358979323846 / 180.0;
inline constexpr int kMinSteps = 4;

/// The record's settled start found (settled_start, kSettleS), the steps counted, and the fit
/// from `start` when excited.
TorsoJointIdentification identify_torso_joint(TorsoRecord record, const TorsoParams& start);
inline constexpr double kSettleS = 0.5;

/// Why the fit of an excited joint `name` is not trusted (empty: trusted); the travel ratio and
/// the residual as TrustLimits says, a parameter at its search bound.
std::vector<std::string> distrust(const std::string& name, const TorsoJointIdentification& id,
                                  const TrustLimits& limits, const TorsoBounds& bounds = {});

}  // namespace gazestab::ident
