# Host only: both run the daemon for seconds of wall time and read what the kernel counts for
# it (heaptrack's hooks, page faults), which qemu-user neither runs fast enough nor counts alike.
if(GAZESTAB_HOST_TOOLS)
  add_test(NAME heaptrack_same_allocations_2s_8s
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/heaptrack_allocations.sh $<TARGET_FILE:gazestab>
            ${PROJECT_SOURCE_DIR}/config/sim.toml)
  set_tests_properties(heaptrack_same_allocations_2s_8s PROPERTIES LABELS unit TIMEOUT 120)
  # The exit summary's memory lines, and no page fault after the first second (pages touched once).
  add_test(NAME memory_no_page_faults_after_1s
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/memory_summary.sh $<TARGET_FILE:gazestab>
            ${PROJECT_SOURCE_DIR}/config/sim.toml)
  set_tests_properties(memory_no_page_faults_after_1s PROPERTIES LABELS unit TIMEOUT 60)
endif()
gazestab_add_test(app_settings_test LABEL unit SOURCES settings_test.cpp settings_schema_test.cpp LIBS gazestab_app)
gazestab_add_test(app_cycle_log_test LABEL unit SOURCES cycle_log_test.cpp LIBS gazestab_app)
gazestab_add_test(app_timing_report_test LABEL unit SOURCES timing_report_test.cpp timing_log_file_test.cpp LIBS gazestab_app)

# The daemon end to end on vcan: gazestab run against gazestab-boards on vcan0 and gazestab-mtx
# on a pty, the test process acting as the torso host (daemon_fixture.hpp). Label vcan: the
# daemon's function; label faults: the daemon under injected faults (findings of issue 12). Both
# fail (not skip) without vcan0 -- run: tools/vcan.sh ctest --test-dir <build> -L "^(vcan|faults)$"
foreach(t daemon_vcan daemon_faults)
  if(t STREQUAL daemon_vcan)
    set(label vcan)
  else()
    set(label faults)
  endif()
  gazestab_add_test(${t}_test LABEL ${label} SOURCES ${t}_test.cpp
    LIBS gazestab_stabilization gazestab_estimation gazestab_icub_can gazestab_robot gazestab_config
    gazestab_hal_can gazestab_faults)
  target_compile_definitions(${t}_test PRIVATE
    GAZESTAB_DAEMON_EXE="$<TARGET_FILE:gazestab>"
    GAZESTAB_BOARDS_EXE="$<TARGET_FILE:gazestab-boards>"
    GAZESTAB_MTX_EXE="$<TARGET_FILE:gazestab-mtx>")
  add_dependencies(${t}_test gazestab gazestab-boards gazestab-mtx)
endforeach()
gazestab_add_test(app_identify_test LABEL unit SOURCES identify_test.cpp LIBS gazestab_app)
gazestab_target_exe(gazestab_exe gazestab)
target_compile_definitions(app_identify_test PRIVATE GAZESTAB_EXE="${gazestab_exe}")
add_dependencies(app_identify_test gazestab)
gazestab_add_test(app_imu_port_test LABEL pty SOURCES imu_port_test.cpp LIBS gazestab_app)
target_compile_definitions(app_imu_port_test PRIVATE GAZESTAB_MTX_EXE="$<TARGET_FILE:gazestab-mtx>")
add_dependencies(app_imu_port_test gazestab-mtx)
gazestab_add_test(app_service_notifier_test LABEL unit SOURCES service_notifier_test.cpp LIBS gazestab_app)
target_compile_definitions(app_service_notifier_test PRIVATE GAZESTAB_EXE="${gazestab_exe}")
add_dependencies(app_service_notifier_test gazestab)
# gazestab check-system's judging and [loop] require_realtime's refusal (a child denied SCHED_FIFO).
gazestab_add_test(app_system_check_test LABEL unit SOURCES system_check_test.cpp LIBS gazestab_app)
target_compile_definitions(app_system_check_test PRIVATE GAZESTAB_EXE="${gazestab_exe}")
add_dependencies(app_system_check_test gazestab)
gazestab_add_test(app_control_protocol_test LABEL unit SOURCES control_protocol_test.cpp LIBS gazestab_app)
# The control socket end to end: gazestab run on the simulated head, commanded by gazestab ctl.
gazestab_add_test(app_control_socket_test LABEL pty SOURCES control_socket_test.cpp LIBS gazestab_app)
target_compile_definitions(app_control_socket_test PRIVATE GAZESTAB_EXE="${gazestab_exe}")
add_dependencies(app_control_socket_test gazestab)
