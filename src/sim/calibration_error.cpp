#include "sim/calibration_error.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace gazestab::sim {

HeadKinematicsModel perturb_kinematics(const HeadKinematicsModel& nominal, double max_length_m,
                                       double max_offset_rad, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> len(-max_length_m, max_length_m);
  std::uniform_real_distribution<double> off(-max_offset_rad, max_offset_rad);
  HeadKinematicsModel m = nominal;

  // Torso (chain rows 0..2) and neck pitch/roll (rows 3, 4): shared with the IMU chain.
  for (std::size_t k = 0; k < 5; ++k) {
    const double dA = len(rng);
    const double dD = len(rng);
    const double dO = off(rng);
    DhLink& link = k < 3 ? m.torso[k] : m.neck[k - 3];
    link.A += dA;
    link.D += dD;
    link.offset += dO;
    m.imu[k].A += dA;
    m.imu[k].D += dD;
    m.imu[k].offset += dO;
  }
  // Neck yaw: one joint offset, separate geometry for the head and the IMU mount.
  {
    const double dO = off(rng);
    m.neck[2].offset += dO;
    m.imu[5].offset += dO;
    m.neck[2].A += len(rng);
    m.neck[2].D += len(rng);
    m.imu[5].A += len(rng);
    m.imu[5].D += len(rng);
  }
  // Eyes tilt: one joint offset, camera placement per eye.
  {
    const double dO = off(rng);
    m.left_eye[0].offset += dO;
    m.right_eye[0].offset += dO;
    m.left_eye[0].A += len(rng);
    m.left_eye[0].D += len(rng);
    m.right_eye[0].A += len(rng);
    m.right_eye[0].D += len(rng);
  }
  // Camera pans.
  for (DhLink* link : {&m.left_eye[1], &m.right_eye[1]}) {
    link->A += len(rng);
    link->D += len(rng);
    link->offset += off(rng);
  }
  return m;
}

namespace {
void accumulate(const DhLink& a, const DhLink& b, KinematicsDifference& d) {
  d.max_length_m = std::max({d.max_length_m, std::abs(a.A - b.A), std::abs(a.D - b.D)});
  d.max_offset_rad = std::max(d.max_offset_rad, std::abs(a.offset - b.offset));
  d.max_alpha_rad = std::max(d.max_alpha_rad, std::abs(a.alpha - b.alpha));
}
}  // namespace

KinematicsDifference difference(const HeadKinematicsModel& a, const HeadKinematicsModel& b) {
  KinematicsDifference d;
  for (std::size_t k = 0; k < 3; ++k) accumulate(a.torso[k], b.torso[k], d);
  for (std::size_t k = 0; k < 3; ++k) accumulate(a.neck[k], b.neck[k], d);
  for (std::size_t k = 0; k < 2; ++k) accumulate(a.left_eye[k], b.left_eye[k], d);
  for (std::size_t k = 0; k < 2; ++k) accumulate(a.right_eye[k], b.right_eye[k], d);
  for (std::size_t k = 0; k < 6; ++k) accumulate(a.imu[k], b.imu[k], d);
  return d;
}

}  // namespace gazestab::sim
