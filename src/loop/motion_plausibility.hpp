// The plausibility monitor of the head's motion: per head joint, the velocity the encoders show
// against the velocity we commanded, as the plant should have answered it. A board that reset to
// its firmware's velocity shift (4 where the robot description says 8) moves its joint 16x
// faster than commanded, and neither the protocol nor the mode report can tell (SET_VEL_SHIFT has
// no read-back); a joint that is blocked or whose board drops our references moves less. This
// unit sees both as a mismatch.
//
//   measured  v_m = LPF( (q_k - q_{k-1}) / (t_k - t_{k-1}) )     the encoders, their receive times
//   expected  v_e = LPF( G(s) e^{-(Td + 1 ms) s} u )              u: the references the boards execute
//   mismatch  |v_m - v_e| > tolerance + share * max(|v_m|, |v_e|)
//
// G is the controller's model of the joint ([estimation] model_neck_* / model_eye_*: gain, natural
// period, damping, dead time; the 1 ms is the boards' cycle before they apply a command), the
// same discretisation as the internal model (est::JointResponseModel); LPF a first-order low-pass
// applied alike to both (the encoders' one-tick steps and the plant's resonance are not judged).
// The relative share keeps plants that differ from the model (gain, delay, damping +-30 %) within
// tolerance; a mismatch lasting the window trips. A joint is not judged near its limits (the
// boards stop it there), while its board is not streaming, or when the caller says so (another
// host commands it); its mismatch time restarts then.
// Pure: no I/O, no clock (times are passed in), no heap. Real-time safe.
#pragma once

#include <array>
#include <cstdint>

#include "estimation/internal_model.hpp"
#include "robot/head_dynamics.hpp"
#include "robot/robot_description.hpp"

namespace gazestab::loop {

/// Settings keys, units and ranges: [can.boards] plausibility_* (src/app/settings_schema.cpp).
struct MotionPlausibilityParams {
  bool enabled = true;
  double tolerance_deg_s = 15.0;       ///< absolute part of the tolerance
  double tolerance_share = 0.6;        ///< relative part, of the larger of the two velocities
  double window_s = 0.15;              ///< a mismatch lasting this long trips
  double filter_time_constant_s = 0.03;  ///< LPF on both velocities
  double limit_margin_deg = 2.0;       ///< not judged this close to a joint limit
  double period_s = 0.01;              ///< the loop's period (one step() per cycle)
  SecondOrderResponse neck = kNeckResponse;  ///< the model of the neck joints
  SecondOrderResponse eyes = kEyeResponse;   ///< the model of the eye joints
};

/// What the monitor judges a head joint by, this cycle.
struct JointMotionInput {
  double commanded_deg_s = 0.0;     ///< the reference the board executed over the last cycle
  double q_deg = 0.0;               ///< latest encoder position
  std::int64_t q_stamp_ns = 0;      ///< its receive time
  bool judged = false;              ///< board streaming, nobody else commanding it
};

class MotionPlausibility {
 public:
  static constexpr int kNone = -1;

  /// `robot` gives the head joints' limits. Not real-time safe (construction).
  MotionPlausibility(const MotionPlausibilityParams& params, const RobotDescription& robot) noexcept;

  /// One cycle, head joint order. Returns the first head joint whose mismatch lasted the window
  /// this cycle (its mismatch time then restarts), or kNone.
  int step(const std::array<JointMotionInput, kNumHeadJoints>& in) noexcept;

  /// The filtered velocities of head joint `i`, deg/s.
  double measured_deg_s(int i) const noexcept { return v_m_[static_cast<std::size_t>(i)]; }
  double expected_deg_s(int i) const noexcept { return v_e_[static_cast<std::size_t>(i)]; }
  /// How long head joint `i` has been beyond tolerance, s.
  double mismatch_s(int i) const noexcept { return mismatch_s_[static_cast<std::size_t>(i)]; }

 private:
  /// The encoders' velocity of joint `i` from its latest sample (held between samples).
  void differentiate(int i, const JointMotionInput& in) noexcept;
  bool near_limit(int i, double q_deg) const noexcept;

  MotionPlausibilityParams params_;
  double alpha_;  ///< the LPF's step factor at the period
  est::JointResponseModel neck_;
  est::JointResponseModel eyes_;
  /// The joint limits less the margin: judged strictly between them.
  std::array<double, kNumHeadJoints> judged_min_deg_{};
  std::array<double, kNumHeadJoints> judged_max_deg_{};
  std::array<double, kNumHeadJoints> q_prev_deg_{};
  std::array<std::int64_t, kNumHeadJoints> stamp_prev_ns_{};
  std::array<double, kNumHeadJoints> v_raw_{};  ///< latest finite difference, deg/s
  std::array<bool, kNumHeadJoints> valid_{};    ///< v_raw_ is from two samples close in time
  std::array<double, kNumHeadJoints> v_m_{};
  std::array<double, kNumHeadJoints> v_e_{};
  std::array<double, kNumHeadJoints> mismatch_s_{};
};

}  // namespace gazestab::loop
