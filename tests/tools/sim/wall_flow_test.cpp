// The camera-free measure's rotation-only floor (tools/sim/wall_flow.hpp): zero for a camera
// that only turns, the true minimum over orientations for one that moves.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>

#include "camera/camera.hpp"
#include "wall_flow.hpp"

namespace gazestab::experiments {
namespace {

constexpr double kWallX = -1.0;  // the default scene's wall
const camera::Intrinsics kCamera{};

Eigen::Matrix3d turn(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a > 0.0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

/// A rotation vector with each component uniform in +-max_rad.
Eigen::Vector3d random_turn(std::mt19937_64& rng, double max_rad) {
  std::uniform_real_distribution<double> u(-max_rad, max_rad);
  return {u(rng), u(rng), u(rng)};
}

Eigen::Matrix4d pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& o) {
  Eigen::Matrix4d H = Eigen::Matrix4d::Identity();
  H.topLeftCorner<3, 3>() = R;
  H.topRightCorner<3, 1>() = o;
  return H;
}

const Eigen::Matrix3d kR = camera::nominal_left_eye_pose().topLeftCorner<3, 3>();
const Eigen::Vector3d kO = camera::nominal_left_eye_pose().topRightCorner<3, 1>();

// The grid lies on the wall, is seen where it was from where it was seen, and a frame pair's
// measure is the grid's from the second pose.
TEST(WallFlow, AFramePairIsTheGridSeenFromTheSecondPose) {
  const Eigen::Matrix4d before = pose(kR * turn({0.1, -0.05, 0.2}), kO);
  const Eigen::Matrix4d after = pose(kR * turn({0.11, -0.04, 0.2}), kO + Eigen::Vector3d(0.01, 0.02, -0.01));
  const WallGrid g = wall_grid(before, kCamera, kWallX);
  for (const auto& p : g.points_root) EXPECT_NEAR(p.x(), kWallX, 1e-12);
  EXPECT_NEAR(wall_flow(g, before.topLeftCorner<3, 3>(), before.topRightCorner<3, 1>(), kCamera), 0.0, 1e-9);
  const FramePairFlow pair = frame_pair_flow(before, after, kCamera, kWallX);
  EXPECT_EQ(pair.px, wall_flow(g, after.topLeftCorner<3, 3>(), after.topRightCorner<3, 1>(), kCamera));
  EXPECT_GT(pair.px, 1.0);
  EXPECT_EQ(pair.floor.px, rotation_floor(g, before.topLeftCorner<3, 3>(), after.topRightCorner<3, 1>(), kCamera).px);
  EXPECT_LT(pair.floor.px, pair.px);
}

// A camera that only turns: whatever its new orientation, turning back leaves nothing, and the
// search finds that orientation from there.
TEST(RotationFloor, ACameraThatOnlyTurnsHasNoFloor) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3d R0 = kR * turn(random_turn(rng, 0.3));
    const Eigen::Vector3d o = kO + 0.05 * random_turn(rng, 1.0);
    const Eigen::Matrix3d R1 = R0 * turn(random_turn(rng, 0.1));
    const WallGrid g = wall_grid(pose(R0, o), kCamera, kWallX);
    ASSERT_GT(wall_flow(g, R1, o, kCamera), 1.0);
    const RotationFloor f = rotation_floor(g, R1, o, kCamera);
    EXPECT_LT(f.px, 1e-6) << "trial " << trial;
    EXPECT_LT(Eigen::AngleAxisd(f.R.transpose() * R0).angle(), 1e-8) << "trial " << trial;
  }
}

// Toward a wall faced squarely, the image only expands about its centre: no rotation helps, the
// floor is the motion itself. Sideways, a turn cancels most of it (not all: a turn moves the
// image's edges more than its centre, a translation along the wall moves it evenly).
TEST(RotationFloor, TranslationTowardTheWallCannotBeTurnedAwaySidewaysMostly) {
  const WallGrid g = wall_grid(pose(kR, kO), kCamera, kWallX);
  const Eigen::Vector3d toward(-0.002, 0.0, 0.0);  // 2 mm toward the wall (x_root backward)
  const double still = wall_flow(g, kR, kO + toward, kCamera);
  const RotationFloor f = rotation_floor(g, kR, kO + toward, kCamera);
  EXPECT_GT(f.px, 0.05);
  EXPECT_NEAR(f.px, still, 1e-9);

  const Eigen::Vector3d sideways(0.0, 0.002, 0.001);
  const double unturned = wall_flow(g, kR, kO + sideways, kCamera);
  const RotationFloor s = rotation_floor(g, kR, kO + sideways, kCamera);
  EXPECT_GT(unturned, 0.4);
  EXPECT_GT(s.px, 0.0);
  EXPECT_LT(s.px, 0.15 * unturned);
}

// For random translations from random poses: the floor is below the motion of keeping the
// orientation and of any other orientation, and no small turn of the one found improves it.
TEST(RotationFloor, IsTheMinimumOverOrientations) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Matrix3d R0 = kR * turn(random_turn(rng, 0.3));
    const Eigen::Vector3d o0 = kO + 0.05 * random_turn(rng, 1.0);
    const Eigen::Vector3d o1 = o0 + random_turn(rng, 0.005);  // up to 5 mm per axis
    const WallGrid g = wall_grid(pose(R0, o0), kCamera, kWallX);
    const RotationFloor f = rotation_floor(g, R0, o1, kCamera);
    SCOPED_TRACE(testing::Message() << "trial " << trial << " floor " << f.px << " px, " << f.iterations
                                    << " steps");
    EXPECT_GT(f.px, 0.0);
    EXPECT_NEAR(f.px, wall_flow(g, f.R, o1, kCamera), 1e-12);
    EXPECT_LE(f.px, wall_flow(g, R0, o1, kCamera));
    for (int k = 0; k < 10; ++k) {
      EXPECT_LE(f.px, wall_flow(g, R0 * turn(random_turn(rng, 0.02)), o1, kCamera));
    }
    for (const double step : {1e-3, 1e-5}) {
      for (int axis = 0; axis < 3; ++axis) {
        for (const double sign : {-1.0, 1.0}) {
          const Eigen::Vector3d w = sign * step * Eigen::Vector3d::Unit(axis);
          EXPECT_GE(wall_flow(g, f.R * turn(w), o1, kCamera), f.px - 1e-9) << "step " << step << " axis " << axis;
        }
      }
    }
  }
}

}  // namespace
}  // namespace gazestab::experiments
