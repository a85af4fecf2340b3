// SimHead's run-time API never touches the heap: global operator new is counted around 2 s of
// stepping, CAN traffic and MT reads (and Eigen's own allocations are forbidden meanwhile).
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "icub_can/icub_can_codec.hpp"
#include "common/allocation_counter.hpp"
#include "sim_test_support.hpp"


namespace gazestab::sim {
namespace {

TEST(SimHeadNoHeap, RunTimeApiDoesNotAllocate) {
  const RobotDescription& r = test::robot_v2();
  SimParams p;
  p.mt_output_settings = 0x00000001;
  auto sim = std::make_unique<SimHead>(r, p, 5);
  const icub_can::JointCan& c = r.joint(Joint::neck_pitch).can;
  std::array<std::uint8_t, 512> buf{};
  hal::CanFrame f;
  std::size_t bytes = 0;
  std::size_t frames = 0;

  const gazestab::test::AllocationCounter allocations;
  Eigen::internal::set_is_malloc_allowed(false);
  sim->can_send(icub_can::encode_set_control_mode(icub_can::axis_address(c), icub_can::ControlMode::velocity));
  sim->set_external_torso_velocity(Eigen::Vector3d(0.1, 0.0, 0.0));
  for (int k = 1; k <= 200; ++k) {
    sim->can_send(icub_can::velocity_move(c, 5.0));
    sim->step_to(static_cast<std::int64_t>(k) * 10'000'000);
    while (sim->can_receive(f)) ++frames;
    bytes += sim->imu_read(buf);
    (void)sim->true_fixation_point();
  }
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(allocations.count(), 0u);
  EXPECT_GT(frames, 400U);
  EXPECT_GT(bytes, 190U * 43U);
}

}  // namespace
}  // namespace gazestab::sim
