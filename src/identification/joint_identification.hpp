// One joint identified from its excitation's record, and whether the result can be trusted:
//   encoders: K, Tw, zeta and the delay from the command's send time to the joint's motion,
//   gyro (neck joints): the same from the gyro's rate along the joint's axis (its delay also holds
//             the gyro's sensing latency),
//   latency:  the gyro's rate against the encoder-derived rate (the encoder fit's velocity),
//             cross-correlated (lag.hpp).
// The combined K, Tw, zeta weight the two fits by their confidence (inverse variance); the dead
// time is the encoders' (the gyro's own is the check: it must equal encoders + latency).
// Offline code.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "identification/lag.hpp"
#include "identification/response_fit.hpp"

namespace gazestab::ident {

struct JointRecord {
  std::vector<TimedValue> command;    ///< velocity sent, rad/s, at its send time, s
  std::vector<TimedValue> position;   ///< encoder, rad, at its receive time
  std::vector<TimedValue> gyro_rate;  ///< gyro along the joint's axis, bias removed, rad/s; empty: none
  double t_begin_s = 0.0;             ///< at rest from here
  double t_end_s = 0.0;
};

/// A value and its 95 % half-width.
struct Estimate {
  double value = 0.0;
  double half_width_95 = 0.0;
};

struct JointIdentification {
  ResponseFit encoders;
  std::optional<ResponseFit> gyro;
  std::optional<LagEstimate> latency;  ///< the gyro behind the encoder-derived rate
  Estimate gain, natural_period_s, damping, dead_time_s;  ///< combined (see above)
  double commanded_travel = 0.0;  ///< sum of |command| dt, rad
  double measured_travel = 0.0;   ///< sum of |encoder steps|, rad
};

/// Inverse-variance mean of estimates (each half-width > 0).
Estimate combine(const std::vector<Estimate>& estimates);

/// Fits the record from `start` (the model the settings have today).
JointIdentification identify_joint(const JointRecord& record, const ResponseParams& start);

struct TrustLimits {
  double max_relative_residual = 0.15;     ///< residual rms over the motion's rms, each fit
  double max_relative_half_width = 0.1;    ///< K, Tw, zeta (this joint's, both fits combined)
  double max_dead_time_half_width_s = 0.003;
  double max_latency_half_width_s = 0.003;
  /// The encoders' travel (sum of |steps|) over the commanded one: a joint that does not follow
  /// is below; above, more than a lightly damped joint's ringing explains.
  double min_travel_ratio = 0.5;
  double max_travel_ratio = 5.0;
  double max_gyro_delay_mismatch_s = 0.003;  ///< gyro delay - (encoder delay + latency)
};

/// Why a joint that travelled `measured` rad for `commanded` did not follow its commands (the
/// ratio outside TrustLimits'); none: it did. Nothing else of such a joint means anything.
std::optional<std::string> travel_mismatch(const std::string& name, double measured, double commanded,
                                           const TrustLimits& limits);

/// Why the identification of `name` is not trusted (one sentence each); empty: trusted.
std::vector<std::string> distrust(const std::string& name, const JointIdentification& id,
                                  const TrustLimits& limits, const ResponseBounds& bounds = {});

}  // namespace gazestab::ident
