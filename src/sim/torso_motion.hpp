// Torso motions of the paper's experiments, as another host would command them. Pure.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>

#include "robot/robot_description.hpp"

namespace gazestab::motion {

using TorsoDeg = std::array<double, kNumTorsoJoints>;  ///< yaw, roll, pitch (robot-part order)

/// Experiment A (paper sec. IV): torso yaw, pitch and roll each to +-20 deg and back at 20 deg/s,
/// then all three together. Waypoints in deg, yaw / roll / pitch.
inline constexpr std::array<TorsoDeg, 16> kExperimentAWaypoints = {{
    {20, 0, 0},   {0, 0, 0},   {-20, 0, 0},  {0, 0, 0},     // yaw
    {0, 0, 20},   {0, 0, 0},   {0, 0, -20},  {0, 0, 0},     // pitch
    {0, 20, 0},   {0, 0, 0},   {0, -20, 0},  {0, 0, 0},     // roll
    {20, 20, 20}, {0, 0, 0},   {-20, -20, -20}, {0, 0, 0},  // all three
}};

/// A velocity-commanding torso controller visiting waypoints at a constant joint speed (every
/// joint reaches the waypoint together), pausing between legs, as the paper's torsoController.
class WaypointTorso {
 public:
  WaypointTorso(std::span<const TorsoDeg> waypoints, double speed_deg_s, double pause_s,
                bool loop);
  /// Velocity command for the torso at time t (s since start) given its measured position.
  /// Real-time safe.
  TorsoDeg command(double t_s, const TorsoDeg& q_deg) noexcept;
  bool finished() const noexcept { return finished_; }
  /// Duration of the whole profile from rest at zero, s.
  double nominal_duration_s() const noexcept;

 private:
  std::span<const TorsoDeg> waypoints_;
  double speed_;
  double pause_;
  bool loop_;
  std::size_t leg_ = 0;
  double pause_until_ = 0.0;
  bool finished_ = false;
};

/// Experiment B: an external agent pushes the torso with band-limited random motion: a sum of
/// sinusoids between 0.2 and 2 Hz per joint, amplitude scaled so each joint stays within
/// +-amplitude_deg, faded in over the first second. Deterministic for a seed.
class RandomPush {
 public:
  static constexpr int kComponents = 6;
  RandomPush(std::uint64_t seed, double amplitude_deg, double f_min_hz = 0.2, double f_max_hz = 2.0);
  /// Velocity of the push at t, deg/s (robot-part order). Real-time safe.
  TorsoDeg velocity(double t_s) const noexcept;
  TorsoDeg position(double t_s) const noexcept;

 private:
  struct Component {
    double amplitude_deg;
    double omega;
    double phase;
  };
  std::array<std::array<Component, kComponents>, kNumTorsoJoints> components_{};
};

}  // namespace gazestab::motion
