// The compensation laws of Roncone et al. 2014: full (eq 15) and decoupled (eq 16) inverse
// kinematics of the fixation-point velocity, and eyes only. Velocities in rad/s, robot-part
// order: neck (pitch, roll, yaw), eyes (tilt, version, vergence).
#pragma once

#include <Eigen/Core>

#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"
#include "stabilization/dls.hpp"

namespace gazestab::stab {

/// The point whose image the eyes keep still: x_s = o_c + d u, on the line from the eyes'
/// midpoint o_c through x_fp (u its direction, D = |x_fp - o_c|), at the stabilization depth d.
/// d = D is the paper's objective, x_s = x_fp; a camera needs the depth of what it looks at.
/// Along the line x_s cannot be moved by turning the eyes, so that row keeps the paper's
/// (vergence follows x_fp); across it, x_s moves d/D as fast as x_fp:
///   v_s = v + (d - D) w x u          (a rigid motion [v; w] at x_fp, w of the eyes' base)
///   J_E_s = J_E + (d/D - 1) (I - u u^T) J_E.
struct StabilizationPoint {
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  double lever = 0.0;  ///< d - D, m: x_s = x_fp + lever u; exactly 0 at the fixation point
  double scale = 1.0;  ///< d / D
  bool at_fixation_point() const noexcept { return lever == 0.0; }
  Eigen::Vector3d x_s(const Eigen::Vector3d& x_fp) const noexcept { return x_fp + lever * u; }
  /// v_s above: the velocity of x_s for a motion v of x_fp and w of the eyes' base.
  Eigen::Vector3d velocity(const Eigen::Vector3d& v, const Eigen::Vector3d& w) const noexcept;
  /// J_E_s above.
  Eigen::Matrix3d eye_jacobian(const Eigen::Matrix3d& J_E) const noexcept;
  /// The part of an error e_fp of x_fp along the line and e_s of x_s across it.
  Eigen::Vector3d error(const Eigen::Vector3d& e_fp, const Eigen::Vector3d& e_s) const noexcept;
};

/// The stabilization point at depth `depth_m` (<= 0: the fixation point itself, as when x_fp is
/// too close to o_c for a direction).
StabilizationPoint stabilization_point(const kin::HeadKinematicsData& data, double depth_m) noexcept;

/// J_NE = [J_TN[:, neck] | [J_E; J_E_w]], 6x6 (the neck and eye columns of J_TNE).
void assemble_J_NE(const kin::HeadKinematicsData& data, kin::Matrix6d& J_NE) noexcept;

/// Neck part of eq 16: q_N_dot = -J_Nw^# w, J_Nw = rotational rows of J_TN's neck columns.
/// \param[in] w  rotation to cancel, rad/s, root frame.   \param[out] q_N_dot  rad/s.
DlsResult neck_law(const kin::HeadKinematicsData& data, const Eigen::Vector3d& w,
                   const DlsParams& dls, Eigen::Vector3d& q_N_dot,
                   SigmaMin sigma_min = SigmaMin::reported) noexcept;

/// Eye part of eq 16 (and the eyes-only law): q_E_dot = -J_E^# v, or -J_E_s^# v_s at a
/// stabilization point off x_fp.
/// \param[in] v  translation of x_fp to cancel, m/s.
/// \param[in] w  rotation of the eyes' base meanwhile, rad/s (read only off x_fp).
/// \param[out] q_E_dot  rad/s.
DlsResult eye_law(const kin::HeadKinematicsData& data, const StabilizationPoint& point,
                  const Eigen::Vector3d& v, const Eigen::Vector3d& w, const DlsParams& dls,
                  Eigen::Vector3d& q_E_dot, SigmaMin sigma_min = SigmaMin::reported) noexcept;

/// The rotation of the eyes' base while this cycle's eye commands act: the estimate's w when it
/// includes our neck, its w_at_eyes when it has our neck's modelled motion, else w plus J_Nw
/// q_N_dot (this cycle's neck command as if executed at once).
Eigen::Vector3d eyes_base_rotation(const kin::HeadKinematicsData& data,
                                   const est::FixationVelocity& x_fp_dot,
                                   const Eigen::Vector3d& q_N_dot) noexcept;

/// Translation of x_fp caused by a neck velocity: J_Nv q_N_dot (translational rows of J_TN's
/// neck columns), m/s.
Eigen::Vector3d neck_translation(const kin::HeadKinematicsData& data,
                                 const Eigen::Vector3d& q_N_dot) noexcept;

/// Decoupled law (eq 16, as in the original headEyes mode): the neck cancels w, the eyes cancel
/// v plus, when x_fp_dot is a disturbance-only estimate (kFF, the internal-model estimates), the
/// translation that the neck's own compensation gives x_fp: q_E_dot = -J_E^# (v + J_Nv q_N_dot),
/// with the neck's modelled velocity when the eye commands act (x_fp_dot.v_own_neck) if the
/// estimate has it, else this cycle's q_N_dot as if executed at once. With the raw-gyro iFB
/// (includes_own_neck_motion) the gyro already sees the neck, and v is used directly. Off x_fp
/// the eyes' base turns meanwhile by eyes_base_rotation().
/// \return the conditioning of the eye solve (the neck's is rarely an issue: not computed).
DlsResult decoupled_law(const kin::HeadKinematicsData& data, const StabilizationPoint& point,
                        const est::FixationVelocity& x_fp_dot, const DlsParams& dls,
                        Eigen::Vector3d& q_N_dot, Eigen::Vector3d& q_E_dot,
                        SigmaMin sigma_min = SigmaMin::reported) noexcept;

/// Full law (eq 15): [q_N_dot; q_E_dot] = -J_NE^# [v; w], damped near singularities; off x_fp
/// the translation rows are x_s's (the neck's columns by v_s, the eyes' by J_E_s).
DlsResult full_law(const kin::HeadKinematicsData& data, const StabilizationPoint& point,
                   const est::FixationVelocity& x_fp_dot, const DlsParams& dls,
                   Eigen::Vector3d& q_N_dot, Eigen::Vector3d& q_E_dot) noexcept;

}  // namespace gazestab::stab
