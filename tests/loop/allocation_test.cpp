// After start the loop allocates nothing: 10 000 cycles of the whole cycle (simulated plant,
// transport, controller: drain, kinematics, estimation, stabilization, command encoding) with
// every operator new and every malloc counted, and Eigen's run-time malloc check armed.
#include <gtest/gtest.h>

#include "common/allocation_counter.hpp"
#include "loop/control_channel.hpp"
#include "lockstep_support.hpp"

namespace gazestab::test {
namespace {

class Allocation : public ::testing::TestWithParam<std::pair<est::Source, stab::Law>> {};

TEST_P(Allocation, TenThousandCyclesAllocateNothing) {
  auto s = sim_settings();
  s.controller.estimation.source = GetParam().first;
  s.controller.stabilization.law = GetParam().second;
  sim::TorsoScript script;
  script.self_motion = true;
  script.push_amplitude_deg = 5.0;
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 4, script);
  sim.run_until(4.2);  // IMU configured, bias calibrated, the torso starting to move
  ASSERT_EQ(sim.controller().phase(), loop::Phase::running);

  Eigen::internal::set_is_malloc_allowed(false);
  const AllocationCounter allocations;
  for (int i = 0; i < 10000; ++i) sim.step();
  const auto count = allocations.count();
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(count, 0u);
  EXPECT_EQ(sim.controller().report().safe, loop::SafeReason::none);  // it really stabilized
}

INSTANTIATE_TEST_SUITE_P(
    Modes, Allocation,
    ::testing::Values(std::pair{est::Source::kff, stab::Law::decoupled},
                      std::pair{est::Source::ifb, stab::Law::decoupled},
                      std::pair{est::Source::fused, stab::Law::full},
                      std::pair{est::Source::fused, stab::Law::eyes_only}));

// The control socket's side of the cycle: the requests applied (disable, enable, each source,
// hold) and the state published, every cycle.
TEST(Allocation, OperatorCommandsAllocateNothing) {
  auto s = sim_settings();  // fused
  sim::TorsoScript script;
  script.self_motion = true;
  sim::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 4, script);
  sim.run_until(4.2);
  ASSERT_EQ(sim.controller().phase(), loop::Phase::running);
  loop::ControlRequest wanted{true, est::Source::fused, 0, 0};
  loop::ControlChannel channel(wanted);

  Eigen::internal::set_is_malloc_allowed(false);
  const AllocationCounter allocations;
  for (int i = 0; i < 10000; ++i) {
    if (i % 1000 == 0) {
      const auto step = static_cast<unsigned>(i / 1000);
      wanted.enabled = step != 1U;
      wanted.source = static_cast<est::Source>(step % 4U);
      wanted.holds += step % 2U;
      channel.post(wanted);
    }
    channel.apply(sim.controller());
    sim.step();
    channel.publish(sim.controller());
  }
  const auto count = allocations.count();
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(count, 0u);
  EXPECT_TRUE(sim.controller().enabled());
  EXPECT_EQ(sim.controller().report().configured, est::Source::kff);  // step 9: 9 % 4
}

TEST(AllocationCounter, SeesAnAllocation) {
  const AllocationCounter allocations;
  auto* p = new int(3);
  void* q = std::malloc(16);
  EXPECT_EQ(allocations.count(), 2u);
  delete p;
  std::free(q);
}

TEST(AllocationDeathTest, EigenCheckIsArmedInThisBuild) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(8, 8);
        m.setZero();
      },
      "Eigen check failed");
}

}  // namespace
}  // namespace gazestab::test
