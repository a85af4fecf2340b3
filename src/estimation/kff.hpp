// Kinematic feed-forward (kFF): the fixation-point motion the torso causes, predicted from the
// torso joint velocities. Roncone et al. 2014, eq 13, with the neck and eye terms left to the
// stabilizer: x_fp_dot = J_TN[:, torso] q_T_dot.
#pragma once

#include <Eigen/Core>

#include "estimation/fixation_velocity.hpp"
#include "kinematics/head_kinematics.hpp"

namespace gazestab::est {

/// \param[in]  data     kinematics of the current pose (J_TN; under KinStatus::parallel_axes its
///                      translational rows are zero, so v comes out zero).
/// \param[in]  q_T_dot  torso velocities, rad/s, robot-part order (yaw, roll, pitch): the torso's
///                      commanded velocities or differentiated encoders.
/// \param[out] x_fp_dot [v; w] of the disturbance, includes_own_neck_motion = false.
void kff_velocity(const kin::HeadKinematicsData& data, const Eigen::Vector3d& q_T_dot,
                  FixationVelocity& x_fp_dot) noexcept;

/// The rotation our own neck motion gives the head: J_TN[3:6, neck] q_N_dot, rad/s, root frame.
/// \param[in] q_N_dot  neck velocities, rad/s, robot-part order (pitch, roll, yaw).
Eigen::Vector3d neck_rotation(const kin::HeadKinematicsData& data,
                              const Eigen::Vector3d& q_N_dot) noexcept;

}  // namespace gazestab::est
