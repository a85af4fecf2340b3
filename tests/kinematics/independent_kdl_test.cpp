// The independent implementation (kdl_reference.hpp: Orocos KDL chains from DH tables typed in
// from the reference, a least-squares fixation point) against gazestab_kinematics: checks the toml
// values, the part-to-chain mapping, FK, x_fp and J_TN on random poses.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "kdl_reference.hpp"
#include "kin_test_support.hpp"

namespace gazestab::kin::test {
namespace {

TEST(HeadKinematicsIndependent, KdlAndLeastSquaresAgree) {
  std::mt19937_64 rng(11);
  for (const char* name : kRobotNames) {
    SCOPED_TRACE(name);
    const RobotDescription& r = robot(name);
    KdlHead kdl(name);
    double worst_x_fp = 0.0;
    double worst_J_TN = 0.0;
    for (int n = 0; n < 500; ++n) {
      const JointVector q = random_pose(r, rng);
      HeadKinematicsData d;
      ASSERT_EQ(compute(r, q, d), KinStatus::ok);
      KdlHeadResult k;
      ASSERT_TRUE(kdl.compute(q, k));
      EXPECT_LT((k.o_l - d.o_left).norm(), 1e-13);
      EXPECT_LT((k.o_r - d.o_right).norm(), 1e-13);
      EXPECT_LT((k.R_l - d.H_left.block<3, 3>(0, 0)).norm(), 1e-13);
      EXPECT_LT((k.R_r - d.H_right.block<3, 3>(0, 0)).norm(), 1e-13);
      EXPECT_LT((k.x_imu - d.x_imu).norm(), 1e-13);
      EXPECT_LT((k.R_imu - d.R_root_imu).norm(), 1e-13);
      const double e_fp = (k.x_fp - d.x_fp).norm() / k.x_fp.norm();
      worst_x_fp = std::max(worst_x_fp, e_fp);
      EXPECT_LT(e_fp, 1e-9) << "pose " << n;
      const std::array<int, 6> part_of_chain = {2, 1, 0, 3, 4, 5};
      for (int c = 0; c < 6; ++c) {
        const Eigen::Matrix<double, 6, 1> col = k.J_TN_chain.col(c);
        const double e = (col - d.J_TN.col(part_of_chain[static_cast<std::size_t>(c)])).norm() /
                         col.norm();
        worst_J_TN = std::max(worst_J_TN, e);
        EXPECT_LT(e, 1e-9) << "J_TN chain column " << c << " pose " << n;
      }
    }
    std::printf("%s vs KDL + least squares, 500 poses: worst relative x_fp %.3g, J_TN %.3g\n", name,
                worst_x_fp, worst_J_TN);
  }
}

}  // namespace
}  // namespace gazestab::kin::test
