#include "stabilization/laws.hpp"

namespace gazestab::stab {

void assemble_J_NE(const kin::HeadKinematicsData& data, kin::Matrix6d& J_NE) noexcept {
  J_NE.leftCols<3>() = data.J_TN.rightCols<3>();
  J_NE.block<3, 3>(0, 3) = data.J_E;
  J_NE.block<3, 3>(3, 3) = data.J_E_w;
}

DlsResult neck_law(const kin::HeadKinematicsData& data, const Eigen::Vector3d& w,
                   const DlsParams& dls, Eigen::Vector3d& q_N_dot, SigmaMin sigma_min) noexcept {
  const Eigen::Matrix3d J_Nw = data.J_TN.bottomRightCorner<3, 3>();
  const Eigen::Vector3d minus_w = -w;
  return dls_solve<3>(J_Nw, minus_w, dls, q_N_dot, sigma_min);
}

DlsResult eye_law(const kin::HeadKinematicsData& data, const Eigen::Vector3d& v,
                  const DlsParams& dls, Eigen::Vector3d& q_E_dot, SigmaMin sigma_min) noexcept {
  const Eigen::Vector3d minus_v = -v;
  return dls_solve<3>(data.J_E, minus_v, dls, q_E_dot, sigma_min);
}

Eigen::Vector3d neck_translation(const kin::HeadKinematicsData& data,
                                 const Eigen::Vector3d& q_N_dot) noexcept {
  return data.J_TN.topRightCorner<3, 3>() * q_N_dot;
}

DlsResult decoupled_law(const kin::HeadKinematicsData& data, const est::FixationVelocity& x_fp_dot,
                        const DlsParams& dls, Eigen::Vector3d& q_N_dot, Eigen::Vector3d& q_E_dot,
                        SigmaMin sigma_min) noexcept {
  neck_law(data, x_fp_dot.w, dls, q_N_dot, SigmaMin::skipped);
  Eigen::Vector3d v = x_fp_dot.v;
  if (!x_fp_dot.includes_own_neck_motion) {
    v += x_fp_dot.has_own_neck_translation ? x_fp_dot.v_own_neck : neck_translation(data, q_N_dot);
  }
  return eye_law(data, v, dls, q_E_dot, sigma_min);
}

DlsResult full_law(const kin::HeadKinematicsData& data, const est::FixationVelocity& x_fp_dot,
                   const DlsParams& dls, Eigen::Vector3d& q_N_dot,
                   Eigen::Vector3d& q_E_dot) noexcept {
  kin::Matrix6d J_NE;
  assemble_J_NE(data, J_NE);
  Eigen::Matrix<double, 6, 1> minus_x_fp_dot;
  minus_x_fp_dot << -x_fp_dot.v, -x_fp_dot.w;
  Eigen::Matrix<double, 6, 1> q_NE_dot;
  const DlsResult result = dls_solve<6>(J_NE, minus_x_fp_dot, dls, q_NE_dot);
  q_N_dot = q_NE_dot.head<3>();
  q_E_dot = q_NE_dot.tail<3>();
  return result;
}

}  // namespace gazestab::stab
