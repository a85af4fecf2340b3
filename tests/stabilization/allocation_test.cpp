// The per-cycle path (kinematics, every estimator source, every law with all shaping on) must not
// touch the heap: Eigen's runtime guard (EIGEN_RUNTIME_NO_MALLOC, aborting eigen_assert) and a
// counting global operator new around 10 000 cycles each.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "common/allocation_counter.hpp"
#include "estimation/est_test_support.hpp"
#include "estimation/estimator.hpp"
#include "stabilization/stabilizer.hpp"


namespace gazestab {
namespace {

using test::kDeg;

TEST(Allocation, CountingNewSeesAllocations) {
  const gazestab::test::AllocationCounter allocations;
  void* p = ::operator new(16);  // a direct call: not elidable like a new-expression
  ::operator delete(p);
  EXPECT_EQ(allocations.count(), 1u);
}

TEST(AllocationDeathTest, EigenGuardAbortsOnDynamicAllocation) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(8, 8);
        m.setZero();
        std::printf("%f\n", m.sum());
      },
      "Eigen check failed");
}

struct Case {
  est::Source source;
  stab::Law law;
  bool integral;
};

TEST(Allocation, TenThousandCyclesAllocateNothing) {
  const RobotDescription& r = test::robot_v2();
  for (const Case& cs : {Case{est::Source::kff, stab::Law::decoupled, false},
                         Case{est::Source::ifb, stab::Law::decoupled, true},
                         Case{est::Source::fused, stab::Law::full, false},
                         Case{est::Source::ifb, stab::Law::eyes_only, false},
                         Case{est::Source::none, stab::Law::full, true}}) {
    est::EstimatorParams ep;
    ep.source = cs.source;
    ep.torso_velocity = est::TorsoVelocitySource::encoders;
    ep.bias.calibration_samples = 300;
    ep.gyro_deadband_rad_s = 0.5 * kDeg;
    stab::StabilizerParams sp;
    sp.law = cs.law;
    sp.integral_neck = cs.integral;
    // Everything constructed before the guarded section.
    est::Estimator estimator(ep);
    stab::Stabilizer stabilizer(r, sp);
    kin::HeadKinematicsData data;
    est::EstimatorInputs in;
    stab::StabilizerCommand command;
    const kin::JointVector q0 = test::q_deg(0, 0, 0, -10, 0, 5, -5, 5, 12);
    const double dt = 0.01;
    double checksum = 0.0;

    Eigen::internal::set_is_malloc_allowed(false);
    const gazestab::test::AllocationCounter allocations;
    for (int k = 0; k < 300; ++k) estimator.calibrate_bias(Eigen::Vector3d(0.001, -0.002, 0.0), dt);
    for (int k = 0; k < 10000; ++k) {
      const double t = k * dt;
      in.q = q0;
      in.q(0) += 0.3 * std::sin(t);           // torso yaw sway
      in.q(2) += 0.1 * std::sin(1.7 * t);     // and pitch
      in.q.segment<3>(3) += command.q_N_dot * dt;
      in.q.segment<3>(6) += command.q_E_dot * dt;
      in.q_T_dot_commanded << 0.3 * std::cos(t), 0.0, 0.17 * std::cos(1.7 * t);
      in.w_S << 0.01 * std::sin(3 * t), 0.3 * std::cos(t), 0.05;
      in.commanded_motion = true;
      estimator.set_imu_stale(k % 1000 > 990);  // exercise the fall-back too
      const kin::KinStatus ks = kin::compute(r, in.q, data);
      const est::FixationVelocity& x = estimator.update(data, ks, in, dt);
      stabilizer.update(data, ks, in.q, x, dt, command);
      checksum += command.q_N_dot.sum() + command.q_E_dot.sum();
      if (k == 5000) stabilizer.reset();
    }
    const auto news = allocations.count();
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(news, 0u) << est::to_string(cs.source) << " / " << stab::to_string(cs.law);
    EXPECT_TRUE(std::isfinite(checksum));
    EXPECT_NE(checksum, 0.0) << "the loop did something";
  }
}

}  // namespace
}  // namespace gazestab
