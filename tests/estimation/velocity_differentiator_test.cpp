// The encoder differentiator: repeated samples between broadcasts, quantized encoders.
#include <gtest/gtest.h>

#include <cmath>

#include "est_test_support.hpp"
#include "estimation/velocity_differentiator.hpp"

namespace gazestab::est {
namespace {

using test::kDeg;

TEST(VelocityDifferentiator, RobustToRepeatedSamplesBetweenBroadcasts) {
  // Loop at 1 ms, torso broadcast every 4 ms: three cycles out of four repeat the sample.
  VelocityDifferentiator<3> diff;
  const double dt = 0.001;
  const Eigen::Vector3d q_dot_true(0.5, -0.2, 0.0);
  Eigen::Vector3d held = Eigen::Vector3d::Zero();
  double max_error = 0.0;
  for (int k = 0; k <= 800; ++k) {
    if (k % 4 == 0) held = q_dot_true * (k * dt);
    const Eigen::Vector3d& v = diff.update(held, dt);
    if (k > 500) max_error = std::max(max_error, (v - q_dot_true).norm());
  }
  EXPECT_LT(max_error, 1e-9);  // after the start transient (tau 20 ms) the raw difference over the elapsed time is exact on a ramp
  // A naive per-cycle difference would read 0, 0, 0, 2.0 rad/s.
  // At rest the estimate decays to zero once the hold time passed.
  for (int k = 0; k < 300; ++k) diff.update(held, dt);
  EXPECT_LT(diff.q_dot().norm(), 1e-4);
}

TEST(VelocityDifferentiator, FiltersQuantizedEncoder) {
  VelocityDifferentiatorParams p;
  p.time_constant_s = 0.05;
  VelocityDifferentiator<1> diff(p);
  const double dt = 0.004, tick = 1.0 / 11.375 * kDeg;  // a coarse head encoder
  const double rate = 10 * kDeg;
  Eigen::Matrix<double, 1, 1> q;
  double max_error = 0.0;
  for (int k = 0; k < 500; ++k) {
    q(0) = std::floor(rate * k * dt / tick) * tick;
    diff.update(q, dt);
    if (k > 200) max_error = std::max(max_error, std::abs(diff.q_dot()(0) - rate));
  }
  EXPECT_LT(max_error, 0.15 * rate);
}

}  // namespace
}  // namespace gazestab::est
