// The compensation laws of Roncone et al. 2014: full (eq 15) and decoupled (eq 16) inverse
// kinematics of the fixation-point velocity, and eyes only. Velocities in rad/s, robot-part
// order: neck (pitch, roll, yaw), eyes (tilt, version, vergence).
#pragma once

#include <Eigen/Core>

#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"
#include "stabilization/dls.hpp"

namespace gazestab::stab {

/// J_NE = [J_TN[:, neck] | [J_E; J_E_w]], 6x6 (the neck and eye columns of J_TNE).
void assemble_J_NE(const kin::HeadKinematicsData& data, kin::Matrix6d& J_NE) noexcept;

/// Neck part of eq 16: q_N_dot = -J_Nw^# w, J_Nw = rotational rows of J_TN's neck columns.
/// \param[in] w  rotation to cancel, rad/s, root frame.   \param[out] q_N_dot  rad/s.
DlsResult neck_law(const kin::HeadKinematicsData& data, const Eigen::Vector3d& w,
                   const DlsParams& dls, Eigen::Vector3d& q_N_dot,
                   SigmaMin sigma_min = SigmaMin::reported) noexcept;

/// Eye part of eq 16 (and the eyes-only law): q_E_dot = -J_E^# v.
/// \param[in] v  translation of x_fp to cancel, m/s.   \param[out] q_E_dot  rad/s.
DlsResult eye_law(const kin::HeadKinematicsData& data, const Eigen::Vector3d& v,
                  const DlsParams& dls, Eigen::Vector3d& q_E_dot,
                  SigmaMin sigma_min = SigmaMin::reported) noexcept;

/// Translation of x_fp caused by a neck velocity: J_Nv q_N_dot (translational rows of J_TN's
/// neck columns), m/s.
Eigen::Vector3d neck_translation(const kin::HeadKinematicsData& data,
                                 const Eigen::Vector3d& q_N_dot) noexcept;

/// Decoupled law (eq 16, as in the original headEyes mode): the neck cancels w, the eyes cancel
/// v plus, when x_fp_dot is a disturbance-only estimate (kFF, the internal-model estimates), the
/// translation that the neck's own compensation gives x_fp: q_E_dot = -J_E^# (v + J_Nv q_N_dot),
/// with the neck's modelled velocity when the eye commands act (x_fp_dot.v_own_neck) if the
/// estimate has it, else this cycle's q_N_dot as if executed at once. With the raw-gyro iFB
/// (includes_own_neck_motion) the gyro already sees the neck, and v is used directly.
/// \return the conditioning of the eye solve (the neck's is rarely an issue: not computed).
DlsResult decoupled_law(const kin::HeadKinematicsData& data, const est::FixationVelocity& x_fp_dot,
                        const DlsParams& dls, Eigen::Vector3d& q_N_dot, Eigen::Vector3d& q_E_dot,
                        SigmaMin sigma_min = SigmaMin::reported) noexcept;

/// Full law (eq 15): [q_N_dot; q_E_dot] = -J_NE^# [v; w], damped near singularities.
DlsResult full_law(const kin::HeadKinematicsData& data, const est::FixationVelocity& x_fp_dot,
                   const DlsParams& dls, Eigen::Vector3d& q_N_dot,
                   Eigen::Vector3d& q_E_dot) noexcept;

}  // namespace gazestab::stab
