#include "estimation/kff.hpp"

namespace gazestab::est {

void kff_velocity(const kin::HeadKinematicsData& data, const Eigen::Vector3d& q_T_dot,
                  FixationVelocity& x_fp_dot) noexcept {
  x_fp_dot.v.noalias() = data.J_TN.topLeftCorner<3, 3>() * q_T_dot;
  x_fp_dot.w.noalias() = data.J_TN.bottomLeftCorner<3, 3>() * q_T_dot;
  x_fp_dot.includes_own_neck_motion = false;
  x_fp_dot.v_own_neck.setZero();
  x_fp_dot.w_at_eyes.setZero();
  x_fp_dot.has_own_neck_translation = false;
}

Eigen::Vector3d neck_rotation(const kin::HeadKinematicsData& data,
                              const Eigen::Vector3d& q_N_dot) noexcept {
  return data.J_TN.bottomRightCorner<3, 3>() * q_N_dot;
}

}  // namespace gazestab::est
