// The excitation of one joint: velocity pulses at the joint's velocity limit, from rest and back
// to rest, of varied lengths (20..100 ms) and spacing (80..240 ms) so the record holds the dead
// time (each pulse starts from rest), the step response's overshoot and the low-frequency gain;
// each pulse's sign is chosen so the planned position (the commanded velocity's integral, with
// room for a gain up to kGainAllowance) stays inside the allowed window around the start, and a
// last pulse brings the joint back to where it started. Pure; offline code.
#pragma once

#include <vector>

#include "identification/response_fit.hpp"

namespace gazestab::ident {

struct ExcitationLimits {
  double velocity = 0.0;        ///< pulse speed, rad/s (the configured velocity limit)
  double window_lo = 0.0;       ///< allowed position, rad, relative to the start (<= 0)
  double window_hi = 0.0;       ///< (>= 0)
  double command_period_s = 0.005;  ///< pulses are whole command periods
};

struct Excitation {
  /// Piecewise constant from t = 0 (time relative to the excitation's start): value i holds from
  /// t_s[i] to t_s[i + 1]; the last is 0 and holds to duration_s.
  std::vector<TimedValue> command;
  double duration_s = 0.0;
  double planned_min = 0.0;  ///< extremes of the planned position (unit gain), rad
  double planned_max = 0.0;

  /// The command at t (0 before 0 and after the last change).
  double velocity_at(double t_s) const noexcept;
};

/// A plant's gain may exceed the model's by this factor: the plan keeps that much room.
inline constexpr double kGainAllowance = 1.4;
inline constexpr int kPulses = 20;
inline constexpr double kLeadRestS = 0.3;
inline constexpr double kTailRestS = 0.5;

/// Throws std::invalid_argument when the window is too narrow for the shortest pulse
/// or the speed is not positive.
Excitation design_excitation(const ExcitationLimits& limits);

}  // namespace gazestab::ident
