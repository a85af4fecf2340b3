// gazestab-slip's camera-free measure (the image motion of wall points between two camera poses)
// and its rotation-only floor: the least image motion any orientation of the second camera could
// leave, given where that camera is. Pure functions; tools code.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>

#include "camera/camera.hpp"

namespace gazestab::experiments {

/// The points where the rays of a 7x5 grid of pixels over eq 17's region (20 px border) of a
/// camera meet the wall plane x_root = wall_x_root, and those pixels.
struct WallGrid {
  static constexpr int kColumns = 7;
  static constexpr int kRows = 5;
  static constexpr std::size_t kSize = kColumns * kRows;
  std::array<Eigen::Vector3d, kSize> points_root;
  std::array<Eigen::Vector2d, kSize> pixels;
};
/// The grid seen from H_root_cam (the camera faces the wall: every ray meets it ahead).
WallGrid wall_grid(const Eigen::Matrix4d& H_root_cam, const camera::Intrinsics& k, double wall_x_root);

/// Mean distance, px, between where `grid`'s points are seen from the camera at (R, o) (its axes
/// and optical centre in the root frame) and the pixels they were seen at.
double wall_flow(const WallGrid& grid, const Eigen::Matrix3d& R, const Eigen::Vector3d& o,
                 const camera::Intrinsics& k);

struct RotationFloor {
  Eigen::Matrix3d R;   ///< the best orientation found
  double px = 0.0;     ///< wall_flow from it, px/frame
  int iterations = 0;  ///< IRLS steps taken
};
/// The orientation R1 of a camera at o1 minimizing wall_flow(grid, R1, o1): what no rotation can
/// cancel of the camera's translation from where `grid` was seen. Iteratively reweighted
/// Gauss-Newton on R1 = R0 exp([w]x) from w = 0 (R0 = the start orientation, e.g. the previous
/// frame's), weights 1/|e_i| so that the sum of the distances, not of their squares, is minimized;
/// at most 50 steps, stopping when a step is below 1e-10 rad (within 1e-8 px of the minimum in
/// tests/tools/sim/wall_flow_test).
RotationFloor rotation_floor(const WallGrid& grid, const Eigen::Matrix3d& R0, const Eigen::Vector3d& o1,
                             const camera::Intrinsics& k);

/// One frame pair of the camera-free measure: the wall_flow from `before` to `after` and its
/// rotation-only floor (rotation_floor at `after`'s position from `before`'s orientation).
struct FramePairFlow {
  double px = 0.0;
  RotationFloor floor;
};
FramePairFlow frame_pair_flow(const Eigen::Matrix4d& before, const Eigen::Matrix4d& after,
                              const camera::Intrinsics& k, double wall_x_root);

}  // namespace gazestab::experiments
