# Xsens MT driver tests. unit: pure codec/parser/state machine; pty: over a pseudo-terminal.
gazestab_add_test(test_xsens_mt_golden LABEL unit SOURCES test_mt_golden.cpp LIBS gazestab_xsens)
gazestab_add_test(test_xsens_mt_parser LABEL unit SOURCES test_mt_parser.cpp LIBS gazestab_xsens)
gazestab_add_test(test_xsens_mt_data LABEL unit SOURCES test_mt_data.cpp LIBS gazestab_xsens)
gazestab_add_test(test_xsens_mt_config LABEL unit SOURCES test_mt_config.cpp LIBS gazestab_xsens)

# Tool tests: the emulator and the imu tool run as subprocesses.
gazestab_add_test(test_xsens_mt_pty LABEL pty SOURCES test_mt_pty.cpp
  LIBS gazestab_xsens gazestab_hal_serial)
gazestab_add_test(test_xsens_imu_decode LABEL unit SOURCES test_imu_decode.cpp LIBS gazestab_xsens)
gazestab_target_exe(mtx_exe gazestab-mtx)
gazestab_target_exe(imu_exe gazestab-imu)
foreach(test_target test_xsens_mt_pty test_xsens_imu_decode)
  target_compile_definitions(${test_target} PRIVATE GAZESTAB_MTX="${mtx_exe}" GAZESTAB_IMU="${imu_exe}")
  add_dependencies(${test_target} gazestab-mtx gazestab-imu)
endforeach()
