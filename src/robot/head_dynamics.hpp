// The iCub head's joint velocity responses (commanded -> actual velocity), stated once: the
// simulated plant (sim::SimParams) is built from them, and they are the C++ defaults of the
// controller's internal model (est::InternalModelParams), which the settings set on the robot
// ([estimation] model_* keys, config/gazestab.toml; see src/app/settings_schema.cpp).
//   G(s) = K e^{-Td s} / (Tw^2 s^2 + 2 zeta Tw s + 1)      neck, eyes
//   G(s) = e^{-Td s} / (tau s + 1)                         torso
#pragma once

namespace gazestab {

struct SecondOrderResponse {
  double gain;              ///< K, (rad/s) / (rad/s)
  double natural_period_s;  ///< Tw = 1/omega_n, s
  double damping;           ///< zeta
  double dead_time_s;       ///< Td, s
};

/// Neck: the identified gyro-to-neck plant (authors' design notes, ../shared/reference/README.md).
inline constexpr SecondOrderResponse kNeckResponse{0.978, 0.016, 0.286, 0.027};
/// Eyes: ASSUMED faster and better damped than the neck (no identification published).
inline constexpr SecondOrderResponse kEyeResponse{1.0, 0.008, 0.7, 0.010};
/// The motor boards apply a VELOCITY_MOVE from their next 1 ms control cycle, s.
inline constexpr double kBoardCycleS = 0.001;
/// Torso: first order on velocity, no dead time, K 1; ASSUMED (identify it on the robot), s.
inline constexpr double kTorsoResponseTimeConstantS = 0.05;

}  // namespace gazestab
