// all_finite: the same answer as Eigen's allFinite, finite components overflowing the sum included.
#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <random>

#include "common/finite.hpp"

namespace gazestab {
namespace {

TEST(AllFinite, AgreesWithAllFiniteOnFiniteOverflowingAndNonFiniteComponents) {
  using limits = std::numeric_limits<double>;
  const std::array<double, 11> values{0.0, -0.0, 1.0, -2.5, 1e308, -1e308, limits::max(),
                                      limits::denorm_min(), limits::infinity(),
                                      -limits::infinity(), limits::quiet_NaN()};
  std::mt19937 rng(14);
  std::uniform_int_distribution<std::size_t> pick(0, values.size() - 1);
  int finite = 0, overflowing = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Eigen::Matrix3d m;
    for (int i = 0; i < 9; ++i) m(i) = values[pick(rng) % (trial % 2 ? values.size() : 8)];
    ASSERT_EQ(all_finite(m), m.allFinite()) << m;
    ASSERT_EQ(all_finite(m.col(0)), m.col(0).allFinite()) << m;
    if (m.allFinite()) {
      ++finite;
      if (!std::isfinite(m.sum())) ++overflowing;
    }
  }
  EXPECT_GT(finite, 5000);
  EXPECT_GT(overflowing, 1000);  // the fallback taken
}

}  // namespace
}  // namespace gazestab
