#include "wall_flow.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace gazestab::experiments {
namespace {

/// Pixel of a point given in the camera frame (z forward).
Eigen::Vector2d pixel(const Eigen::Vector3d& p_cam, const camera::Intrinsics& k) {
  return {k.fx * p_cam.x() / p_cam.z() + k.cx, k.fy * p_cam.y() / p_cam.z() + k.cy};
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

}  // namespace

WallGrid wall_grid(const Eigen::Matrix4d& H_root_cam, const camera::Intrinsics& k, double wall_x_root) {
  constexpr double kBorder = 20.0;  // eq 17's
  const Eigen::Matrix3d R = H_root_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d o = H_root_cam.topRightCorner<3, 1>();
  WallGrid g;
  for (int i = 0; i < WallGrid::kColumns; ++i) {
    for (int j = 0; j < WallGrid::kRows; ++j) {
      const double u = kBorder + i * (k.width - 2.0 * kBorder) / (WallGrid::kColumns - 1);
      const double v = kBorder + j * (k.height - 2.0 * kBorder) / (WallGrid::kRows - 1);
      const Eigen::Vector3d ray = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const auto n = static_cast<std::size_t>(i * WallGrid::kRows + j);
      g.points_root[n] = o + ((wall_x_root - o.x()) / ray.x()) * ray;
      g.pixels[n] = {u, v};
    }
  }
  return g;
}

double wall_flow(const WallGrid& grid, const Eigen::Matrix3d& R, const Eigen::Vector3d& o,
                 const camera::Intrinsics& k) {
  double sum = 0.0;
  for (std::size_t n = 0; n < WallGrid::kSize; ++n) {
    const Eigen::Vector2d e = pixel(R.transpose() * (grid.points_root[n] - o), k) - grid.pixels[n];
    sum += std::hypot(e.x(), e.y());
  }
  return sum / static_cast<double>(WallGrid::kSize);
}

RotationFloor rotation_floor(const WallGrid& grid, const Eigen::Matrix3d& R0, const Eigen::Vector3d& o1,
                             const camera::Intrinsics& k) {
  constexpr int kMaxSteps = 50;
  constexpr double kStepTolerance = 1e-10;  // rad
  constexpr double kMinDistance = 1e-12;    // px: caps the weight of a point already in place
  RotationFloor best{R0, wall_flow(grid, R0, o1, k), 0};
  Eigen::Matrix3d R = R0;
  for (int step = 1; step <= kMaxSteps; ++step) {
    // R exp([d]x) moves a camera-frame point p by p x d to first order.
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (std::size_t n = 0; n < WallGrid::kSize; ++n) {
      const Eigen::Vector3d p = R.transpose() * (grid.points_root[n] - o1);
      const Eigen::Vector2d e = pixel(p, k) - grid.pixels[n];
      Eigen::Matrix<double, 2, 3> d_pixel;
      d_pixel << k.fx / p.z(), 0.0, -k.fx * p.x() / (p.z() * p.z()), 0.0, k.fy / p.z(),
          -k.fy * p.y() / (p.z() * p.z());
      const Eigen::Matrix<double, 2, 3> J = d_pixel * skew(p);
      const double w = 1.0 / std::max(e.norm(), kMinDistance);
      H += w * J.transpose() * J;
      g += w * J.transpose() * e;
    }
    const Eigen::Vector3d d = -H.ldlt().solve(g);
    if (!d.allFinite()) break;
    const double angle = d.norm();
    if (angle > 0.0) R = R * Eigen::AngleAxisd(angle, d / angle).toRotationMatrix();
    const double px = wall_flow(grid, R, o1, k);
    best.iterations = step;
    if (px < best.px) {
      best.R = R;
      best.px = px;
    }
    if (angle < kStepTolerance) break;
  }
  return best;
}

FramePairFlow frame_pair_flow(const Eigen::Matrix4d& before, const Eigen::Matrix4d& after,
                              const camera::Intrinsics& k, double wall_x_root) {
  const WallGrid grid = wall_grid(before, k, wall_x_root);
  const Eigen::Vector3d o1 = after.topRightCorner<3, 1>();
  return {wall_flow(grid, after.topLeftCorner<3, 3>(), o1, k),
          rotation_floor(grid, before.topLeftCorner<3, 3>(), o1, k)};
}

}  // namespace gazestab::experiments
