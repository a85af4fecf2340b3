#include "kinematics/head_kinematics.hpp"

#include <cmath>
#include <cstddef>

namespace gazestab::kin {
namespace {

using Eigen::Matrix4d;
using Eigen::Vector3d;

Vector3d origin(const Matrix4d& H) { return H.block<3, 1>(0, 3); }
Vector3d z_axis(const Matrix4d& H) { return H.block<3, 1>(0, 2); }

/// Quantities of eq 11 shared by tau_l, tau_r (eq 3) and their derivatives.
struct RayPair {
  double xi0 = 0.0;       ///< z_l . z_r
  Vector3d xi1_l;         ///< z_l - xi0 z_r   (numerator direction of tau_l)
  Vector3d xi1_r;         ///< xi0 z_l - z_r   (numerator direction of tau_r)
  Vector3d xi2;           ///< o_l - o_r
  double xi3 = 0.0;       ///< xi0^2 - 1
  double tau_l = 0.0;
  double tau_r = 0.0;
};

/// Fills the eq-11 terms; false (pair untouched beyond xi*) when the axes are parallel.
bool ray_pair(const Vector3d& o_l, const Vector3d& z_l, const Vector3d& o_r, const Vector3d& z_r,
              RayPair& rp) noexcept {
  rp.xi0 = z_l.dot(z_r);
  rp.xi3 = rp.xi0 * rp.xi0 - 1.0;
  if (!(std::abs(rp.xi3) >= kParallelAxesTolerance)) return false;  // also catches NaN
  rp.xi1_l = z_l - rp.xi0 * z_r;
  rp.xi1_r = rp.xi0 * z_l - z_r;
  rp.xi2 = o_l - o_r;
  rp.tau_l = rp.xi1_l.dot(rp.xi2) / rp.xi3;
  rp.tau_r = rp.xi1_r.dot(rp.xi2) / rp.xi3;
  return true;
}

/// Directional derivative of x_fp (eq 4) given the derivatives of o_l, z_l, o_r, z_r along one
/// joint-space direction (the chain rule of eqs 8-12 with the quotient rule for tau).
Vector3d d_x_fp(const RayPair& rp, const Vector3d& z_l, const Vector3d& z_r,
                const Vector3d& d_o_l, const Vector3d& d_z_l, const Vector3d& d_o_r,
                const Vector3d& d_z_r) noexcept {
  const double d_xi0 = d_z_l.dot(z_r) + z_l.dot(d_z_r);
  const Vector3d d_xi1_l = d_z_l - d_xi0 * z_r - rp.xi0 * d_z_r;
  const Vector3d d_xi1_r = d_xi0 * z_l + rp.xi0 * d_z_l - d_z_r;
  const Vector3d d_xi2 = d_o_l - d_o_r;
  const double d_xi3 = 2.0 * rp.xi0 * d_xi0;
  const double d_tau_l = (d_xi1_l.dot(rp.xi2) + rp.xi1_l.dot(d_xi2) - rp.tau_l * d_xi3) / rp.xi3;
  const double d_tau_r = (d_xi1_r.dot(rp.xi2) + rp.xi1_r.dot(d_xi2) - rp.tau_r * d_xi3) / rp.xi3;
  // d P_l = d o_l + d tau_l z_l + tau_l d z_l (eq 9), likewise P_r; x_fp = (P_l + P_r) / 2.
  return 0.5 * (d_o_l + d_tau_l * z_l + rp.tau_l * d_z_l + d_o_r + d_tau_r * z_r +
                rp.tau_r * d_z_r);
}

void reset(HeadKinematicsData& data) noexcept {
  for (auto& H : data.oMi) H.setIdentity();
  data.H_left.setIdentity();
  data.H_right.setIdentity();
  data.H_imu.setIdentity();
  data.o_left.setZero();
  data.o_right.setZero();
  data.z_left.setZero();
  data.z_right.setZero();
  data.x_fp.setZero();
  data.tau_left = 0.0;
  data.tau_right = 0.0;
  data.J_E.setZero();
  data.J_E_w.setZero();
  data.J_TN.setZero();
  data.x_imu.setZero();
  data.R_root_imu.setIdentity();
}

}  // namespace

void dh_transform(const DhLink& link, double q, Matrix4d& H) noexcept {
  const double theta = q + link.offset;
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const double ca = std::cos(link.alpha);
  const double sa = std::sin(link.alpha);
  H << c, -s * ca, s * sa, c * link.A,  //
      s, c * ca, -c * sa, s * link.A,   //
      0.0, sa, ca, link.D,              //
      0.0, 0.0, 0.0, 1.0;
}

KinStatus fixation_point(const Vector3d& o_left, const Vector3d& z_left, const Vector3d& o_right,
                         const Vector3d& z_right, Vector3d& x_fp) noexcept {
  RayPair rp;
  if (!ray_pair(o_left, z_left, o_right, z_right, rp)) return KinStatus::parallel_axes;
  x_fp = 0.5 * (o_left + rp.tau_l * z_left + o_right + rp.tau_r * z_right);
  return KinStatus::ok;
}

KinStatus compute(const HeadKinematicsModel& model, const TorsoChainMap& torso_chain_from_part,
                  const JointVector& q_part_rad, HeadKinematicsData& data) noexcept {
  if (!q_part_rad.allFinite()) {
    reset(data);
    return KinStatus::non_finite_joints;
  }

  // Joint angles in chain order: torso (as mapped), neck, then the eyes' tilt and pans (eq 6).
  std::array<double, 6> q_TN{};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::uint8_t part = torso_chain_from_part[i];
    eigen_assert(part < kNumTorsoJoints);
    q_TN[i] = q_part_rad(part);
  }
  q_TN[3] = q_part_rad(index(Joint::neck_pitch));
  q_TN[4] = q_part_rad(index(Joint::neck_roll));
  q_TN[5] = q_part_rad(index(Joint::neck_yaw));
  const double t_c = q_part_rad(index(Joint::eyes_tilt));
  const double v_s = q_part_rad(index(Joint::eyes_version));
  const double v_g = q_part_rad(index(Joint::eyes_vergence));
  const double p_l = v_s + 0.5 * v_g;
  const double p_r = v_s - 0.5 * v_g;

  // Torso and neck frames.
  Matrix4d H_link;
  data.oMi[0] = model.H0;
  for (std::size_t k = 0; k < 6; ++k) {
    dh_transform(k < 3 ? model.torso[k] : model.neck[k - 3], q_TN[k], H_link);
    data.oMi[k + 1].noalias() = data.oMi[k] * H_link;
  }
  const Matrix4d& H_head = data.oMi[6];

  // Cameras: tilt then pan, then the camera end transform.
  Matrix4d H_tilt_l;
  Matrix4d H_tilt_r;
  Matrix4d H_tmp;
  dh_transform(model.left_eye[0], t_c, H_link);
  H_tilt_l.noalias() = H_head * H_link;
  dh_transform(model.left_eye[1], p_l, H_link);
  H_tmp.noalias() = H_tilt_l * H_link;
  data.H_left.noalias() = H_tmp * model.eye_HN;
  dh_transform(model.right_eye[0], t_c, H_link);
  H_tilt_r.noalias() = H_head * H_link;
  dh_transform(model.right_eye[1], p_r, H_link);
  H_tmp.noalias() = H_tilt_r * H_link;
  data.H_right.noalias() = H_tmp * model.eye_HN;

  data.o_left = origin(data.H_left);
  data.o_right = origin(data.H_right);
  data.z_left = z_axis(data.H_left);
  data.z_right = z_axis(data.H_right);

  // IMU chain (own DH rows, same joints as the torso+neck chain).
  H_tmp = model.H0;
  for (std::size_t k = 0; k < 6; ++k) {
    dh_transform(model.imu[k], q_TN[k], H_link);
    data.H_imu.noalias() = H_tmp * H_link;
    H_tmp = data.H_imu;
  }
  data.H_imu.noalias() = H_tmp * model.imu_HN;
  data.x_imu = origin(data.H_imu);
  data.R_root_imu = data.H_imu.block<3, 3>(0, 0);

  // Joint axes (z of the frame before each joint) and their origins.
  const Vector3d a_t = z_axis(H_head);  // common tilt axis, through origin(H_head)
  const Vector3d p_t = origin(H_head);
  const Vector3d a_pl = z_axis(H_tilt_l);
  const Vector3d p_pl = origin(H_tilt_l);
  const Vector3d a_pr = z_axis(H_tilt_r);
  const Vector3d p_pr = origin(H_tilt_r);

  // Cyclopean eye frame angular velocity = mean of the two cameras' angular velocities.
  data.J_E_w.col(0) = a_t;
  data.J_E_w.col(1) = 0.5 * (a_pl + a_pr);
  data.J_E_w.col(2) = 0.25 * (a_pl - a_pr);

  // Rotational rows of J_TN: the joint axes, placed in robot-part columns.
  auto part_column = [&](std::size_t k) -> Eigen::Index {
    return k < 3 ? static_cast<Eigen::Index>(torso_chain_from_part[k])
                 : static_cast<Eigen::Index>(k);
  };
  for (std::size_t k = 0; k < 6; ++k) {
    data.J_TN.block<3, 1>(3, part_column(k)) = z_axis(data.oMi[k]);
  }

  RayPair rp;
  if (!ray_pair(data.o_left, data.z_left, data.o_right, data.z_right, rp)) {
    data.x_fp.setZero();
    data.tau_left = 0.0;
    data.tau_right = 0.0;
    data.J_E.setZero();
    data.J_TN.topRows<3>().setZero();
    return KinStatus::parallel_axes;
  }
  data.tau_left = rp.tau_l;
  data.tau_right = rp.tau_r;
  data.x_fp = 0.5 * (data.o_left + rp.tau_l * data.z_left + data.o_right + rp.tau_r * data.z_right);

  // Geometric Jacobians of the optical centres (J^G) and analytic Jacobians of the optical axes
  // (J^A = axis x z) w.r.t. the tilt and each eye's own pan (eq 12).
  const Vector3d& z_l = data.z_left;
  const Vector3d& z_r = data.z_right;
  const Vector3d d_o_l_t = a_t.cross(data.o_left - p_t);
  const Vector3d d_z_l_t = a_t.cross(z_l);
  const Vector3d d_o_r_t = a_t.cross(data.o_right - p_t);
  const Vector3d d_z_r_t = a_t.cross(z_r);
  const Vector3d d_o_l_p = a_pl.cross(data.o_left - p_pl);
  const Vector3d d_z_l_p = a_pl.cross(z_l);
  const Vector3d d_o_r_p = a_pr.cross(data.o_right - p_pr);
  const Vector3d d_z_r_p = a_pr.cross(z_r);

  // eq 8: the tilt moves both cameras; eq 9: version moves both pans by +1;
  // eq 10: vergence moves the left pan by +1/2 and the right by -1/2.
  data.J_E.col(0) = d_x_fp(rp, z_l, z_r, d_o_l_t, d_z_l_t, d_o_r_t, d_z_r_t);
  data.J_E.col(1) = d_x_fp(rp, z_l, z_r, d_o_l_p, d_z_l_p, d_o_r_p, d_z_r_p);
  data.J_E.col(2) =
      d_x_fp(rp, z_l, z_r, 0.5 * d_o_l_p, 0.5 * d_z_l_p, -0.5 * d_o_r_p, -0.5 * d_z_r_p);

  // Translational rows of J_TN: x_fp rigid with the head.
  for (std::size_t k = 0; k < 6; ++k) {
    data.J_TN.block<3, 1>(0, part_column(k)) =
        z_axis(data.oMi[k]).cross(data.x_fp - origin(data.oMi[k]));
  }
  return KinStatus::ok;
}

KinStatus compute(const RobotDescription& robot, const JointVector& q_part_rad,
                  HeadKinematicsData& data) noexcept {
  return compute(robot.kin, robot.torso_chain_from_part, q_part_rad, data);
}

void assemble_J_TNE(const HeadKinematicsData& data, Matrix6x9d& J_TNE) noexcept {
  J_TNE.leftCols<6>() = data.J_TN;
  J_TNE.block<3, 3>(0, 6) = data.J_E;
  J_TNE.block<3, 3>(3, 6) = data.J_E_w;
}

const char* to_string(KinStatus status) noexcept {
  switch (status) {
    case KinStatus::ok: return "ok";
    case KinStatus::parallel_axes: return "parallel optical axes (vergence ~ 0)";
    case KinStatus::non_finite_joints: return "non-finite joint angle";
  }
  return "unknown";
}

}  // namespace gazestab::kin
