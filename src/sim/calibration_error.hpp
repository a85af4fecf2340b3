// Kinematic calibration error of the simulated robot: the plant's DH lengths and joint offsets
// differ from the controller's nominal description by seeded random amounts.
#pragma once

#include <random>

#include "robot/robot_description.hpp"

namespace gazestab::sim {

/// Draws the plant's kinematic model from the nominal one. Each *physical* quantity gets one
/// error, so chains sharing a link stay consistent with each other:
///  - torso links and neck pitch/roll: dA, dD, d_offset applied to the torso/neck chain AND to
///    the same rows of the IMU chain (the IMU rides on the same joints);
///  - neck yaw: one d_offset for both chains (one joint), dA/dD separately for the head chain
///    and for the IMU row (that row encodes the sensor's mounting point);
///  - eyes tilt: one d_offset (one joint), dA/dD per eye (two cameras);
///  - each camera pan: its own dA, dD, d_offset.
/// Every error is uniform in [-max, +max]: `max_length_m` for A and D, `max_offset_rad` for
/// offsets. alpha, H0 and the end transforms are left exact. Draws from `rng` in a fixed order.
/// Not real-time (start-up only).
HeadKinematicsModel perturb_kinematics(const HeadKinematicsModel& nominal, double max_length_m,
                                       double max_offset_rad, std::mt19937_64& rng);

/// Largest |A - A'|, |D - D'| (m) and |offset - offset'| (rad) over every row of two models.
struct KinematicsDifference {
  double max_length_m = 0.0;
  double max_offset_rad = 0.0;
  double max_alpha_rad = 0.0;
};
KinematicsDifference difference(const HeadKinematicsModel& a, const HeadKinematicsModel& b);

}  // namespace gazestab::sim
