// The quantity every estimator produces and the stabilizer consumes: the 6-D velocity of the
// fixation point, x_fp_dot = [v; w] (paper eq 13), root frame.
#pragma once

#include <Eigen/Core>

#include "common/finite.hpp"

namespace gazestab::est {

/// Fixation-point velocity [v; w] in the root frame.
struct FixationVelocity {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< translational velocity of x_fp, m/s
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  ///< rotational velocity of the head at x_fp, rad/s
  /// true when the estimate already contains the head motion caused by our own neck commands
  /// (iFB on the raw gyro, which measures the total head motion); false when it is the
  /// disturbance only (kFF, the internal-model estimates). The stabilizer adds the neck's own
  /// translation of x_fp to the eye law only when false.
  bool includes_own_neck_motion = false;
  /// The translation of x_fp our own neck motion gives when the eye commands of this cycle take
  /// effect (internal model of the neck's response to our commands), m/s; valid when
  /// has_own_neck_translation. Without it the eye law takes the neck's command of this cycle
  /// as already executed.
  Eigen::Vector3d v_own_neck = Eigen::Vector3d::Zero();
  /// The rotation of the eyes' base when the eye commands of this cycle take effect: the
  /// disturbance then plus our neck's modelled motion, rad/s; valid when has_own_neck_translation.
  /// Only a stabilization point off x_fp reads it (its lever arm about x_fp).
  Eigen::Vector3d w_at_eyes = Eigen::Vector3d::Zero();
  bool has_own_neck_translation = false;
  /// The static gains of the neck's and the eyes' velocity loops (actual / commanded velocity)
  /// the estimate's model assumes: the stabilizer divides its commands by those above 1.
  double neck_gain = 1.0;
  double eye_gain = 1.0;

  void set_zero() noexcept {
    v.setZero();
    w.setZero();
    v_own_neck.setZero();
    w_at_eyes.setZero();
    has_own_neck_translation = false;
  }
  bool all_finite() const noexcept {
    return gazestab::all_finite(v) && gazestab::all_finite(w) && gazestab::all_finite(v_own_neck) &&
           gazestab::all_finite(w_at_eyes);
  }
};

}  // namespace gazestab::est
