#include "stabilization/laws.hpp"

namespace gazestab::stab {

Eigen::Vector3d StabilizationPoint::velocity(const Eigen::Vector3d& v,
                                             const Eigen::Vector3d& w) const noexcept {
  return v + lever * w.cross(u);
}

Eigen::Matrix3d StabilizationPoint::eye_jacobian(const Eigen::Matrix3d& J_E) const noexcept {
  const Eigen::RowVector3d along = u.transpose() * J_E;
  return J_E + (scale - 1.0) * (J_E - u * along);
}

Eigen::Vector3d StabilizationPoint::error(const Eigen::Vector3d& e_fp,
                                          const Eigen::Vector3d& e_s) const noexcept {
  return e_s + u * u.dot(e_fp - e_s);
}

StabilizationPoint stabilization_point(const kin::HeadKinematicsData& data, double depth_m) noexcept {
  StabilizationPoint point;
  const Eigen::Vector3d o_c = 0.5 * (data.o_left + data.o_right);
  const Eigen::Vector3d line = data.x_fp - o_c;
  const double D = line.norm();
  constexpr double kMinDistance = 1e-3;  // m: below it x_fp gives no direction
  if (!(depth_m > 0.0) || !(D > kMinDistance) || depth_m == D) return point;
  point.u = line / D;
  point.lever = depth_m - D;
  point.scale = depth_m / D;
  return point;
}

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

DlsResult eye_law(const kin::HeadKinematicsData& data, const StabilizationPoint& point,
                  const Eigen::Vector3d& v, const Eigen::Vector3d& w, const DlsParams& dls,
                  Eigen::Vector3d& q_E_dot, SigmaMin sigma_min) noexcept {
  if (point.at_fixation_point()) {
    const Eigen::Vector3d minus_v = -v;
    return dls_solve<3>(data.J_E, minus_v, dls, q_E_dot, sigma_min);
  }
  const Eigen::Vector3d minus_v_s = -point.velocity(v, w);
  return dls_solve<3>(point.eye_jacobian(data.J_E), minus_v_s, dls, q_E_dot, sigma_min);
}

Eigen::Vector3d eyes_base_rotation(const kin::HeadKinematicsData& data,
                                   const est::FixationVelocity& x_fp_dot,
                                   const Eigen::Vector3d& q_N_dot) noexcept {
  if (x_fp_dot.includes_own_neck_motion) return x_fp_dot.w;
  if (x_fp_dot.has_own_neck_translation) return x_fp_dot.w_at_eyes;
  return x_fp_dot.w + data.J_TN.bottomRightCorner<3, 3>() * q_N_dot;
}

Eigen::Vector3d neck_translation(const kin::HeadKinematicsData& data,
                                 const Eigen::Vector3d& q_N_dot) noexcept {
  return data.J_TN.topRightCorner<3, 3>() * q_N_dot;
}

DlsResult decoupled_law(const kin::HeadKinematicsData& data, const StabilizationPoint& point,
                        const est::FixationVelocity& x_fp_dot, const DlsParams& dls,
                        Eigen::Vector3d& q_N_dot, Eigen::Vector3d& q_E_dot,
                        SigmaMin sigma_min) noexcept {
  neck_law(data, x_fp_dot.w, dls, q_N_dot, SigmaMin::skipped);
  Eigen::Vector3d v = x_fp_dot.v;
  if (!x_fp_dot.includes_own_neck_motion) {
    v += x_fp_dot.has_own_neck_translation ? x_fp_dot.v_own_neck : neck_translation(data, q_N_dot);
  }
  return eye_law(data, point, v, eyes_base_rotation(data, x_fp_dot, q_N_dot), dls, q_E_dot, sigma_min);
}

DlsResult full_law(const kin::HeadKinematicsData& data, const StabilizationPoint& point,
                   const est::FixationVelocity& x_fp_dot, const DlsParams& dls,
                   Eigen::Vector3d& q_N_dot, Eigen::Vector3d& q_E_dot) noexcept {
  kin::Matrix6d J_NE;
  assemble_J_NE(data, J_NE);
  Eigen::Matrix<double, 6, 1> minus_x_fp_dot;
  if (point.at_fixation_point()) {
    minus_x_fp_dot << -x_fp_dot.v, -x_fp_dot.w;
  } else {
    for (int j = 0; j < 3; ++j) {
      J_NE.block<3, 1>(0, j) = point.velocity(J_NE.block<3, 1>(0, j), J_NE.block<3, 1>(3, j));
    }
    J_NE.block<3, 3>(0, 3) = point.eye_jacobian(data.J_E);
    minus_x_fp_dot << -point.velocity(x_fp_dot.v, x_fp_dot.w), -x_fp_dot.w;
  }
  Eigen::Matrix<double, 6, 1> q_NE_dot;
  const DlsResult result = dls_solve<6>(J_NE, minus_x_fp_dot, dls, q_NE_dot);
  q_N_dot = q_NE_dot.head<3>();
  q_E_dot = q_NE_dot.tail<3>();
  return result;
}

}  // namespace gazestab::stab
