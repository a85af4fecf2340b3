# The daemon end to end on vcan (GitHub issue 4): gazestab run against gazestab-boards on vcan0
# and gazestab-mtx on a pty, the test process acting as the torso host. Label vcan: they fail
# (not skip) without vcan0 -- run: tools/vcan.sh ctest --test-dir <build> -L "^vcan$" -R Daemon
gazestab_add_test(daemon_vcan_test LABEL vcan SOURCES daemon_vcan_test.cpp
  LIBS gazestab_stabilization gazestab_icub_can gazestab_hal_can)
target_compile_definitions(daemon_vcan_test PRIVATE
  GAZESTAB_DAEMON_EXE="$<TARGET_FILE:gazestab>"
  GAZESTAB_BOARDS_EXE="$<TARGET_FILE:gazestab-boards>"
  GAZESTAB_MTX_EXE="$<TARGET_FILE:gazestab-mtx>")
add_dependencies(daemon_vcan_test gazestab gazestab-boards gazestab-mtx)
