# gazestab-imu's decode and dump as a user runs them; dump against gazestab-mtx on a pty.
gazestab_target_exe(imu_exe gazestab-imu)
gazestab_target_exe(mtx_exe gazestab-mtx)
set_property(GLOBAL APPEND PROPERTY gazestab_unit_targets gazestab-imu gazestab-mtx)
add_test(NAME GazestabImu.DecodeExitCodesDumpTimestamps
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/imu_cli_test.sh ${imu_exe} ${mtx_exe} ${PROJECT_SOURCE_DIR})
set_tests_properties(GazestabImu.DecodeExitCodesDumpTimestamps PROPERTIES LABELS pty TIMEOUT 60)
