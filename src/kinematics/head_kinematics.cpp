#include "kinematics/head_kinematics.hpp"

#include <cmath>
#include <cstddef>
#include <cstring>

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

// The helpers below are forced inline (always_inline): called a few times a cycle each, their
// calls, arguments through memory and the 0.5 scalings of d_x_fp's third call not folded cost
// about 220 instructions a cycle (tools/perf/callgrind-cycle.sh).

/// Directional derivative of x_fp (eq 4) given the derivatives of o_l, z_l, o_r, z_r along one
/// joint-space direction (the chain rule of eqs 8-12 with the quotient rule for tau).
[[gnu::always_inline]] inline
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

/// sin_cos() itself, for the chains here.
[[gnu::always_inline]] inline
void sin_cos_of(double angle, double& sin_angle, double& cos_angle) noexcept {
  if (!(std::abs(angle) <= 1e5)) {
    sin_angle = std::sin(angle);
    cos_angle = std::cos(angle);
    return;
  }
  // angle = n pi/2 + z, pi/2 subtracted in three parts (Cody-Waite) so z keeps its digits.
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kPiOver2[3] = {2 * 7.85398125648498535156e-1, 2 * 3.77489470793079817668e-8,
                                  2 * 2.69515142907905952645e-15};
  // std::nearbyint's n without its libm call: 1.5 * 2^52 leaves no fraction bit, so the sum
  // rounds to the nearest integer (ties to even); copysign keeps -0's sign as nearbyint does.
  constexpr double kRoundingShift = 6755399441055744.0;
  const double n = std::copysign((angle * kTwoOverPi + kRoundingShift) - kRoundingShift, angle);
  const double z = ((angle - n * kPiOver2[0]) - n * kPiOver2[1]) - n * kPiOver2[2];
  const double zz = z * z;
  const double s = z + z * zz * (((((1.58962301576546568060e-10 * zz - 2.50507477628578072866e-8) * zz +
                                     2.75573136213857245213e-6) * zz - 1.98412698295895385996e-4) * zz +
                                   8.33333333332211858878e-3) * zz - 1.66666666666666307295e-1);
  const double c = 1.0 - 0.5 * zz +
                   zz * zz * (((((-1.13585365213876817300e-11 * zz + 2.08757008419747316778e-9) * zz -
                                 2.75573141792967388112e-7) * zz + 2.48015872888517045348e-5) * zz -
                               1.38888888888730564116e-3) * zz + 4.16666666666665929218e-2);
  switch (static_cast<long>(n) & 3) {  // the quadrant
    case 0: sin_angle = s; cos_angle = c; return;
    case 1: sin_angle = c; cos_angle = -s; return;
    case 2: sin_angle = -s; cos_angle = -c; return;
    default: sin_angle = -c; cos_angle = s; return;
  }
}

/// cos and sin of one angle, and of its sum and difference with another.
struct SinCos {
  double c = 1.0, s = 0.0;
  SinCos() = default;
  explicit SinCos(double angle) noexcept { sin_cos_of(angle, s, c); }
  SinCos(double cos_angle, double sin_angle) noexcept : c(cos_angle), s(sin_angle) {}
  SinCos plus(const SinCos& b) const noexcept { return {c * b.c - s * b.s, s * b.c + c * b.s}; }
  SinCos minus(const SinCos& b) const noexcept { return {c * b.c + s * b.s, s * b.c - c * b.s}; }
};

HeadKinematics::Link prepare(const DhLink& row) noexcept {
  return {std::cos(row.offset), std::sin(row.offset), row.A, row.D, std::cos(row.alpha),
          std::sin(row.alpha)};
}

bool same_turn(const DhLink& a, const DhLink& b) noexcept {
  return a.alpha == b.alpha && a.offset == b.offset;
}

bool same_link(const DhLink& a, const DhLink& b) noexcept {
  return a.A == b.A && a.D == b.D && same_turn(a, b);
}

/// out's axes those of H Rz(q + offset) Tz(D) Tx(A) Rx(alpha), column by column: the joint
/// turns H's x and y axes, alpha the new y and z. H affine; out is not H.
[[gnu::always_inline]] inline
void turn_axes(const Matrix4d& H, const HeadKinematics::Link& link, const SinCos& q,
               Matrix4d& out) noexcept {
  const SinCos theta = q.plus({link.cos_offset, link.sin_offset});
  const Vector3d x = H.block<3, 1>(0, 0);
  const Vector3d y = H.block<3, 1>(0, 1);
  const Vector3d z = H.block<3, 1>(0, 2);
  const Vector3d y1 = theta.c * y - theta.s * x;
  out.block<3, 1>(0, 0) = theta.c * x + theta.s * y;
  out.block<3, 1>(0, 1) = link.cos_alpha * y1 + link.sin_alpha * z;
  out.block<3, 1>(0, 2) = link.cos_alpha * z - link.sin_alpha * y1;
  out.row(3) << 0.0, 0.0, 0.0, 1.0;
}

/// out's origin that of H Rz(q + offset) Tz(D) Tx(A) Rx(alpha): H's moved by D along H's z and
/// by A along the new x, out's (turned already).
[[gnu::always_inline]] inline
void move_origin(const Matrix4d& H, const HeadKinematics::Link& link, Matrix4d& out) noexcept {
  out.block<3, 1>(0, 3) =
      H.block<3, 1>(0, 3) + link.D * H.block<3, 1>(0, 2) + link.A * out.block<3, 1>(0, 0);
}

/// out = H Rz(q + offset) Tz(D) Tx(A) Rx(alpha) (dh_transform's matrix). H affine; out is not H.
[[gnu::always_inline]] inline
void append_link(const Matrix4d& H, const HeadKinematics::Link& link, const SinCos& q,
                 Matrix4d& out) noexcept {
  turn_axes(H, link, q, out);
  move_origin(H, link, out);
}

/// out = a b for affine a, b (the last rows are not multiplied out).
void compose(const Matrix4d& a, const Matrix4d& b, Matrix4d& out) noexcept {
  out.topLeftCorner<3, 3>().noalias() = a.topLeftCorner<3, 3>() * b.topLeftCorner<3, 3>();
  out.topRightCorner<3, 1>().noalias() = a.topLeftCorner<3, 3>() * b.topRightCorner<3, 1>();
  out.topRightCorner<3, 1>() += a.topRightCorner<3, 1>();
  out.row(3) << 0.0, 0.0, 0.0, 1.0;
}

/// J_TN's robot-part column of torso+neck chain link k.
Eigen::Index part_column(const HeadKinematics& kin, std::size_t k) noexcept {
  return k < 3 ? static_cast<Eigen::Index>(kin.torso_chain_from_part()[k]) : static_cast<Eigen::Index>(k);
}

void reset(HeadKinematicsData& data) noexcept {
  data.frames_valid = false;
  data.status_of_outputs = KinStatus::non_finite_joints;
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

void sin_cos(double angle, double& sin_angle, double& cos_angle) noexcept {
  sin_cos_of(angle, sin_angle, cos_angle);
}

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

HeadKinematics::HeadKinematics(const HeadKinematicsModel& model,
                               const TorsoChainMap& torso_chain_from_part) noexcept
    : H0_(model.H0),
      eye_HN_(model.eye_HN),
      imu_HN_(model.imu_HN),
      torso_chain_from_part_(torso_chain_from_part) {
  for (std::size_t i = 0; i < 3; ++i) eigen_assert(torso_chain_from_part[i] < kNumTorsoJoints);
  for (std::size_t k = 0; k < 6; ++k) {
    const DhLink& row = k < 3 ? model.torso[k] : model.neck[k - 3];
    torso_neck_[k] = prepare(row);
    imu_[k] = prepare(model.imu[k]);
    if (imu_shared_ == k && same_link(row, model.imu[k])) ++imu_shared_;
    if (imu_same_axes_ == k && same_turn(row, model.imu[k])) ++imu_same_axes_;
  }
  for (std::size_t k = 0; k < 2; ++k) {
    left_eye_[k] = prepare(model.left_eye[k]);
    right_eye_[k] = prepare(model.right_eye[k]);
  }
  eyes_share_tilt_axes_ = same_turn(model.left_eye[0], model.right_eye[0]);
  eye_HN_is_identity_ = model.eye_HN == Matrix4d::Identity();
}

HeadKinematics::HeadKinematics(const RobotDescription& robot) noexcept
    : HeadKinematics(robot.kin, robot.torso_chain_from_part) {}

KinStatus compute(const HeadKinematicsModel& model, const TorsoChainMap& torso_chain_from_part,
                  const JointVector& q_part_rad, HeadKinematicsData& data) noexcept {
  return compute(HeadKinematics(model, torso_chain_from_part), q_part_rad, data);
}

namespace {

/// The torso+neck frames oMi, the IMU's pose and the rotational rows of J_TN (the joints' axes),
/// from the torso and neck angles alone.
void torso_neck_frames(const HeadKinematics& kin, const JointVector& q_part_rad,
                       HeadKinematicsData& data) noexcept {
  // One sin/cos pair per joint, in chain order: torso (as mapped), then neck.
  std::array<SinCos, 6> q_TN;
  for (std::size_t i = 0; i < 3; ++i) {
    q_TN[i] = SinCos(q_part_rad(kin.torso_chain_from_part()[i]));
    q_TN[i + 3] = SinCos(q_part_rad(index(Joint::neck_pitch) + static_cast<int>(i)));
  }
  data.oMi[0] = kin.H0();
  for (std::size_t k = 0; k < 6; ++k) append_link(data.oMi[k], kin.torso_neck()[k], q_TN[k], data.oMi[k + 1]);

  // IMU chain: its own rows after those it shares with the torso+neck chain (same joints), the
  // torso+neck frames' axes while its rows turn alike.
  Matrix4d H_imu = data.oMi[kin.imu_shared()];
  for (std::size_t k = kin.imu_shared(); k < 6; ++k) {
    Matrix4d H_next;
    if (k < kin.imu_same_axes()) {
      H_next = data.oMi[k + 1];
      move_origin(H_imu, kin.imu()[k], H_next);
    } else {
      append_link(H_imu, kin.imu()[k], q_TN[k], H_next);
    }
    H_imu = H_next;
  }
  compose(H_imu, kin.imu_HN(), data.H_imu);
  data.x_imu = origin(data.H_imu);
  data.R_root_imu = data.H_imu.block<3, 3>(0, 0);

  // Rotational rows of J_TN: the joint axes (z of the frame before each joint).
  for (std::size_t k = 0; k < 6; ++k) {
    data.J_TN.block<3, 1>(3, part_column(kin, k)) = z_axis(data.oMi[k]);
  }
  data.frames_valid = true;
}

/// A camera's frame: its pan link after its tilt frame, then the camera end transform (none
/// when it is the identity: the product would change nothing but the signs of zeros).
[[gnu::always_inline]] inline
void camera_frame(const HeadKinematics& kin, const Matrix4d& H_tilt, const HeadKinematics::Link& pan_link,
                  const SinCos& pan, Matrix4d& H_camera) noexcept {
  if (kin.eye_HN_is_identity()) {
    append_link(H_tilt, pan_link, pan, H_camera);
    return;
  }
  Matrix4d H_pan;
  append_link(H_tilt, pan_link, pan, H_pan);
  compose(H_pan, kin.eye_HN(), H_camera);
}

/// The rest of compute(), on the head frame oMi[6]: the cameras, x_fp, J_E, J_E_w and the
/// translational rows of J_TN.
KinStatus eyes_and_fixation(const HeadKinematics& kin, const JointVector& q_part_rad,
                            HeadKinematicsData& data) noexcept {
  // The eyes' tilt, version and half the vergence (the pans, eq 6, by the angle sums).
  const SinCos tilt(q_part_rad(index(Joint::eyes_tilt)));
  const SinCos version(q_part_rad(index(Joint::eyes_version)));
  const SinCos half_vergence(0.5 * q_part_rad(index(Joint::eyes_vergence)));
  const SinCos pan_l = version.plus(half_vergence);
  const SinCos pan_r = version.minus(half_vergence);
  const Matrix4d& H_head = data.oMi[6];

  // Cameras: tilt then pan, then the camera end transform.
  Matrix4d H_tilt_l;
  Matrix4d H_tilt_r;
  append_link(H_head, kin.left_eye()[0], tilt, H_tilt_l);
  if (kin.eyes_share_tilt_axes()) {
    H_tilt_r = H_tilt_l;
    move_origin(H_head, kin.right_eye()[0], H_tilt_r);
  } else {
    append_link(H_head, kin.right_eye()[0], tilt, H_tilt_r);
  }
  camera_frame(kin, H_tilt_l, kin.left_eye()[1], pan_l, data.H_left);
  camera_frame(kin, H_tilt_r, kin.right_eye()[1], pan_r, data.H_right);

  data.o_left = origin(data.H_left);
  data.o_right = origin(data.H_right);
  data.z_left = z_axis(data.H_left);
  data.z_right = z_axis(data.H_right);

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
    data.J_TN.block<3, 1>(0, part_column(kin, k)) =
        z_axis(data.oMi[k]).cross(data.x_fp - origin(data.oMi[k]));
  }
  return KinStatus::ok;
}

/// eyes_and_fixation(), its angles and status kept for compute_moved().
KinStatus eyes_from_head(const HeadKinematics& kin, const JointVector& q_part_rad,
                         HeadKinematicsData& data) noexcept {
  data.status_of_outputs = eyes_and_fixation(kin, q_part_rad, data);
  data.q_of_outputs = q_part_rad;
  return data.status_of_outputs;
}

}  // namespace

KinStatus compute(const HeadKinematics& kin, const JointVector& q_part_rad,
                  HeadKinematicsData& data) noexcept {
  if (!q_part_rad.allFinite()) {
    reset(data);
    return KinStatus::non_finite_joints;
  }
  torso_neck_frames(kin, q_part_rad, data);
  return eyes_from_head(kin, q_part_rad, data);
}

KinStatus compute_moved(const HeadKinematics& kin, const JointVector& q_part_rad,
                        HeadKinematicsData& data) noexcept {
  // Bit for bit (memcmp: the outputs are a function of the bits, -0 and +0 included).
  const auto unmoved = [&](int first, int count) {
    return std::memcmp(data.q_of_outputs.data() + first, q_part_rad.data() + first,
                       static_cast<std::size_t>(count) * sizeof(double)) == 0;
  };
  if (!data.frames_valid || !unmoved(0, 6)) return compute(kin, q_part_rad, data);
  if (unmoved(6, 3)) return data.status_of_outputs;
  if (!q_part_rad.tail<3>().allFinite()) return compute(kin, q_part_rad, data);
  return eyes_from_head(kin, q_part_rad, data);
}

KinStatus compute(const RobotDescription& robot, const JointVector& q_part_rad,
                  HeadKinematicsData& data) noexcept {
  return compute(HeadKinematics(robot), q_part_rad, data);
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
