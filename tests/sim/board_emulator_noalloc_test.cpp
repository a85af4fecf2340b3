// The emulator's receive() and step_1ms() must not touch the heap (real-time paths; the lead's
// simulated head runs them inside the control loop). Counts every operator new in this binary.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <new>

#include "common/allocation_counter.hpp"
#include "sim/board_emulator.hpp"
#include "config/robot_loader.hpp"


namespace gazestab::boards {
namespace {

TEST(BoardEmulatorNoAlloc, ReceiveAndStepDoNotAllocate) {
  const RobotDescription robot =
      load_robot_description(std::filesystem::path(GAZESTAB_SOURCE_DIR) / "config/robots/icub-v2.toml");
  BoardEmulator emu(robot);
  const auto& version = robot.joint(Joint::eyes_version).can;
  const hal::CanFrame mode = icub_can::encode_set_control_mode({3, 0}, icub_can::ControlMode::velocity);
  const hal::CanFrame move = icub_can::velocity_move(version, 10.0, 1e6);
  const hal::CanFrame hello = icub_can::encode_get_firmware_version({2, 1});
  std::size_t frames = 0;
  const gazestab::test::AllocationCounter allocations;
  emu.receive(mode);
  emu.receive(hello);
  for (int t = 0; t < 6000; ++t) {
    if (t % 10 == 0) emu.receive(move);
    emu.step_1ms();
    frames += emu.outputs().size();
    emu.clear_outputs();
  }
  EXPECT_EQ(allocations.count(), 0u);
  EXPECT_GT(frames, 6000U);
  EXPECT_NEAR(emu.position_deg(Joint::eyes_version), 30.0, 0.01);  // ran into its +30 deg limit
}

}  // namespace
}  // namespace gazestab::boards
