# The simulated world, the stand-in for the hardware (as ArduPilot's SITL and ros2_control's mock
# components): nothing here is on the control path, which never includes it.
#
# gazestab_board_emulator: the head/torso motor-board firmware as pure logic (frames in, frames
# out, step_1ms()); the boards of the simulated head and of gazestab-boards on vcan.
add_library(gazestab_board_emulator STATIC board_emulator.cpp)
gazestab_warnings(gazestab_board_emulator)
target_include_directories(gazestab_board_emulator PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_board_emulator PUBLIC gazestab_robot gazestab_icub_can)

# gazestab_sim: the simulated iCub head plant (joint dynamics driven by the board firmware
# emulator, IMU as MT bytes, kinematic calibration error), the torso's motions, the transport
# that puts it behind loop::Transport, and the lockstep runner. Used in-process by the daemon's
# sim mode and in lockstep by the tests and experiments. No heap after construction, no syscalls.
add_library(gazestab_sim STATIC
  sim_params.cpp
  joint_plant.cpp
  calibration_error.cpp
  imu_sim.cpp
  sim_head.cpp
  torso_motion.cpp
  sim_transport.cpp
  lockstep.cpp)
gazestab_warnings(gazestab_sim)
target_include_directories(gazestab_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_sim PUBLIC
  gazestab_loop gazestab_kinematics gazestab_robot gazestab_xsens gazestab_icub_can
  gazestab_board_emulator gazestab_hal_os)
