// Parameters of the simulated iCub head plant (SimHead): joint dynamics, IMU error model, MT
// serial stream and kinematic calibration error. Plain data with documented units and defaults;
// validated once by validate() at construction.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "robot/head_dynamics.hpp"
#include "robot/robot_description.hpp"
#include "sim/board_emulator.hpp"

namespace gazestab::sim {

/// Commanded velocity -> actual velocity of one joint:
///   second order  G(s) = K e^{-Td s} / (Tw^2 s^2 + 2 zeta Tw s + 1)
///   first order   G(s) = K e^{-Td s} / (tau s + 1)       (when second_order == false)
/// Discretised exactly (zero-order hold) at the 1 ms physics step; the dead time is a fixed ring
/// of round(Td / 1 ms) samples (at most JointDynamics::kMaxDelaySteps).
struct JointDynamics {
  static constexpr int kMaxDelaySteps = 64;  ///< ring capacity: dead time <= 64 ms

  bool second_order = true;
  double gain = 1.0;        ///< K, (rad/s) / (rad/s)
  double Tw_s = kNeckResponse.natural_period_s;  ///< natural period Tw = 1/omega_n, s (second order)
  double zeta = kNeckResponse.damping;           ///< damping ratio (second order), > 0
  double tau_s = kTorsoResponseTimeConstantS;  ///< time constant, s (first order)
  double dead_time_s = 0.0; ///< Td, s, rounded to whole 1 ms steps
};

/// The simulated plant is the head's documented responses (robot/head_dynamics.hpp: the
/// identified neck, the assumed eyes and torso); change a simulated joint here or per SimParams.
constexpr JointDynamics second_order(const SecondOrderResponse& r) {
  return JointDynamics{true, r.gain, r.natural_period_s, r.damping, 0.0, r.dead_time_s};
}
inline constexpr JointDynamics kNeckDynamics = second_order(kNeckResponse);
inline constexpr JointDynamics kEyeDynamics = second_order(kEyeResponse);
inline constexpr JointDynamics kTorsoDynamics{false, 1.0, 0.0, 0.0, kTorsoResponseTimeConstantS, 0.0};

struct SimParams {
  /// Turns every imperfection off: gyro noise, bias, bias random walk, IMU latency (processing
  /// and serial time), random sample phase and counter start, and the kinematic calibration
  /// error. Joint dynamics stay, and so does encoder quantisation (the boards' behaviour).
  bool ideal = false;

  // ---- Time -------------------------------------------------------------------------------
  /// The caller's clock at construction, ns (e.g. CLOCK_MONOTONIC for the daemon's sim mode,
  /// 0 for lockstep experiments). Physics advances in 1 ms steps from here.
  std::int64_t start_time_ns = 0;

  // ---- Joints -------------------------------------------------------------------------------
  /// Initial true joint angles, robot-part order (see gazestab::Joint), deg. Vergence 5 deg
  /// keeps the fixation point defined.
  std::array<double, kNumJoints> initial_q_deg{0, 0, 0, 0, 0, 0, 0, 0, 5.0};
  JointDynamics neck = kNeckDynamics;   ///< neck pitch, roll, yaw
  JointDynamics eyes = kEyeDynamics;    ///< eyes tilt, version, vergence
  JointDynamics torso = kTorsoDynamics; ///< torso yaw, roll, pitch

  /// Board firmware options (tools/boards). home_deg is ignored: the boards start at
  /// initial_q_deg like the joints.
  boards::EmulatorOptions boards{};

  // ---- Kinematic calibration error (plant DH vs the controller's nominal description) ------
  double calib_length_error_m = 1e-3;     ///< A and D: uniform in +-this, m
  double calib_offset_error_deg = 0.5;    ///< joint offsets: uniform in +-this, deg

  // ---- IMU (Xsens MTx) ------------------------------------------------------------------------
  /// true: the MTx streams its stored configuration from power-up (Measurement state); false:
  /// it waits in Config state for the host's configuration and GoToMeasurement.
  bool mt_start_in_measurement = true;
  std::uint16_t mt_period = 1152;          ///< SetPeriod units (1/115200 s): 1152 = 100 Hz, 225 = 512 Hz
  std::uint16_t mt_output_mode = 0x0002;   ///< OUTPUTMODE_CALIB (+ optional TEMP/ORIENT)
  std::uint32_t mt_output_settings = 0x00000001;  ///< sample counter, float, acc+gyr+mag
  std::uint32_t serial_baud = 115200;      ///< bit/s
  std::uint32_t serial_bits_per_byte = 10; ///< 8N1 = 10 (8N2 = 11)
  double mt_processing_latency_s = 0.31e-3;  ///< calibrated data acquisition + computation ([UM] p-35)
  double gyro_noise_density_dps_rthz = 0.1;  ///< white noise, deg/s/sqrt(Hz) (MTx, +-1200 deg/s range)
  double gyro_bias_max_dps = 1.0;            ///< constant bias per run, uniform in +-this per axis, deg/s
  double gyro_bias_walk_dps_rts = 0.01;      ///< bias random walk, deg/s/sqrt(s) (assumed)
  double gyro_range_dps = 1200.0;            ///< output saturates here, deg/s
  double mag_inclination_deg = 60.0;         ///< earth-field dip (field points down and toward -x_root)
  /// Transport delay after the MTx (a USB-serial converter's latency timer: FTDI's default is
  /// 16 ms), s: every byte reaches the reader this much later.
  double imu_extra_latency_s = 0.0;
  /// Where the MTx's sample grid sits after power-up and after each GoToMeasurement, s from that
  /// instant; empty: drawn per seed in [0, one sample period) (a real MTx's clock is not the
  /// host's, so any phase against the loop occurs). Both are 0 in ideal mode.
  std::optional<double> imu_sample_phase_s{};
};

/// Bounds of draw_plant's spread: a dead time varies by +-spread x this, s (0.3 -> +-11 ms), and
/// the extra IMU latency is drawn in [0, kSpreadImuLatencyMaxS] whenever spread > 0.
inline constexpr double kSpreadDeadTimeS = 0.037;
inline constexpr double kSpreadImuLatencyMaxS = 0.020;

/// `p` with a plant drawn from `seed`: each gain, natural period, damping and time constant of
/// the neck, the eyes and the torso uniformly within +-spread of its value in `p`, each dead time
/// within +-spread x kSpreadDeadTimeS (not below 0), the extra IMU latency drawn in
/// [0, kSpreadImuLatencyMaxS] (replacing p's). spread 0 returns `p` unchanged. Not real-time.
SimParams draw_plant(SimParams p, double spread, std::uint64_t seed);

/// Why `p` cannot be simulated, or an empty view when it is valid.
std::string_view validate(const SimParams& p);

}  // namespace gazestab::sim
