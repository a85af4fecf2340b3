// The stabilizer the loop runs: the configured law (decoupled eq 16, full eq 15, eyes only), the
// optional integral neck law, the fixation-point position hold and the limits, over a const
// robot description and preallocated state. Fixed-size Eigen, no heap, noexcept.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>

#include "robot/robot_description.hpp"
#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"
#include "stabilization/dls.hpp"
#include "stabilization/laws.hpp"
#include "stabilization/limits.hpp"

namespace gazestab::stab {

enum class Law : std::uint8_t {
  decoupled,  ///< eq 16: neck cancels w, eyes cancel v (+ the neck's own translation)
  full,       ///< eq 15: damped -J_NE^# [v; w]
  eyes_only,  ///< neck 0, eyes -J_E^# v
};
/// Names of Law, by value: to_string and logs.
inline constexpr std::array<std::string_view, 3> kLawNames{"decoupled", "full", "eyes_only"};
/// The settings' spelling of Law, by value ([stabilization] control; experiment labels).
inline constexpr std::array<std::string_view, 3> kLawSettingNames{"neck_eyes", "full", "eyes"};

enum class StabStatus : std::uint8_t {
  ok,
  eyes_singular,        ///< kinematics parallel_axes: eye commands zero (neck still compensates)
  invalid_kinematics,   ///< kinematics non_finite_joints: all zero
  non_finite_estimate,  ///< x_fp_dot or dt not finite: all zero
  non_finite_output,    ///< a command came out non-finite: all zero
};

const char* to_string(Law law) noexcept;
const char* to_string(StabStatus status) noexcept;

/// Bits of StabilizerCommand::limited.
enum LimitBit : std::uint8_t {
  kNeckVelocity = 1u << 0,
  kEyeVelocity = 1u << 1,
  kNeckAcceleration = 1u << 2,
  kEyeAcceleration = 1u << 3,
  kNeckPosition = 1u << 4,
  kEyePosition = 1u << 5,
  kVergenceFloor = 1u << 6,
  kIntegralClamp = 1u << 7,
};

struct LimitParams {
  // Settings keys, units, ranges and defaults: settings schema, [stabilization].
  /// Per-joint velocity limits, rad/s (pitch, roll, yaw | tilt, version, vergence), > 0. No
  /// physical maximum is documented; the original logged an error above 60 deg/s.
  Eigen::Vector3d neck_max_velocity = Eigen::Vector3d::Constant(0.87266462599716477);
  Eigen::Vector3d eye_max_velocity = Eigen::Vector3d::Constant(1.7453292519943295);
  /// Per-joint acceleration limits, rad/s^2, > 0.
  Eigen::Vector3d neck_max_acceleration = Eigen::Vector3d::Constant(17.453292519943295);
  Eigen::Vector3d eye_max_acceleration = Eigen::Vector3d::Constant(52.359877559829883);
  /// The slowdown toward each position limit (slow_near_limits).
  StopParams stop{};
  /// Vergence is never driven below this, rad (fixation point defined; the original clamped
  /// at 1 deg, iKinGazeCtrl stopped stabilizing below 4).
  double vergence_min = 0.034906585039886591;
};

struct StabilizerParams {
  // Settings keys, units, ranges and defaults: settings schema, [stabilization]; the members
  // without a key (integral_limit, position_error_limit) are fixed here.
  Law law = Law::decoupled;
  DlsParams dls{};
  /// Integral neck law (later iCub controller): q_N_dot = -K J_Nw^# integral(w dt). Used only
  /// when the estimate includes our own neck motion (iFB), since only then the integral is the
  /// head's orientation error.
  bool integral_neck = false;
  /// K, 1/s. Original 10, iKinGazeCtrl 11 (the original rejected >= 20).
  double integral_gain = 11.0;
  /// Anti-windup: each component of the integral clamped to +-this, rad (20 deg).
  double integral_limit = 0.3490658503988659;
  /// Position hold: the eyes also drive x_fp back to the point captured at start,
  /// x_fp_dot += -k (x_fp - x_fp_ref), 1/s. 0 disables.
  double position_gain = 0.5;
  /// The hold error is clamped to this length, m.
  double position_error_limit = 0.05;
  /// Stabilization depth d, m (StabilizationPoint, laws.hpp): the eyes keep still the image of
  /// what lies this far along the gaze; 0 = the fixation point (the paper's objective).
  double depth_m = 0.0;
  LimitParams limits{};
};

/// One cycle's output. q_N_dot / q_E_dot in rad/s, robot-part order.
struct StabilizerCommand {
  Eigen::Vector3d q_N_dot = Eigen::Vector3d::Zero();  ///< neck pitch, roll, yaw
  Eigen::Vector3d q_E_dot = Eigen::Vector3d::Zero();  ///< eyes tilt, version, vergence
  StabStatus status = StabStatus::ok;
  std::uint8_t limited = 0;   ///< LimitBit mask of the shaping that acted this cycle
};

class Stabilizer {
 public:
  /// Joint limits are copied from the description (deg -> rad).
  Stabilizer(const RobotDescription& robot, const StabilizerParams& params) noexcept;

  /// Stop: clears the integral, the previous command (acceleration limit starts from 0) and the
  /// position reference (captured again at the next valid update).
  void reset() noexcept;

  /// Holds this fixation point instead of the one captured at the first update, m, root frame
  /// (and the stabilization point on the line to it, taken at the next update).
  void set_reference(const Eigen::Vector3d& x_fp_ref) noexcept;
  bool has_reference() const noexcept { return has_reference_; }
  const Eigen::Vector3d& reference() const noexcept { return x_fp_ref_; }

  /// Changes the stabilization depth from the next update (non-finite or < 0: refused, false);
  /// the hold's stabilization point is taken again on the line to the held fixation point.
  bool set_depth(double depth_m) noexcept;
  double depth() const noexcept { return depth_m_; }

  /// \param[in]  data        kinematics at q.
  /// \param[in]  kin_status  result of kin::compute.
  /// \param[in]  q           measured joints, rad, robot-part order (for the limits).
  /// \param[in]  x_fp_dot    estimate to cancel.
  /// \param[in]  dt          loop period, s.
  /// \param[out] command     velocity references and status.
  StabStatus update(const kin::HeadKinematicsData& data, kin::KinStatus kin_status,
                    const kin::JointVector& q, const est::FixationVelocity& x_fp_dot, double dt,
                    StabilizerCommand& command) noexcept;

  const StabilizerParams& params() const noexcept { return params_; }
  const Eigen::Vector3d& integral() const noexcept { return integral_w_; }

 private:
  StabStatus stop(StabStatus status, StabilizerCommand& command) noexcept;
  /// The position hold's velocity, m/s: k times the error along the line of x_fp, across it of
  /// x_s, clamped.
  Eigen::Vector3d hold_velocity(const kin::HeadKinematicsData& data,
                                const StabilizationPoint& point) noexcept;

  StabilizerParams params_;
  Eigen::Vector3d neck_min_, neck_max_, eye_min_, eye_max_;  ///< position limits, rad
  Eigen::Vector3d integral_w_ = Eigen::Vector3d::Zero();    ///< integral of w, rad
  Eigen::Vector3d prev_q_N_dot_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_q_E_dot_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_fp_ref_ = Eigen::Vector3d::Zero();
  bool has_reference_ = false;
  double depth_m_ = 0.0;
  Eigen::Vector3d x_s_ref_ = Eigen::Vector3d::Zero();  ///< valid unless x_s_ref_pending_
  bool x_s_ref_pending_ = true;
};

}  // namespace gazestab::stab
