# gazestab-boards on vcan0 against the codec (label vcan: fails, never skips, without vcan0).
gazestab_add_test(icub_can_boards_vcan_test LABEL vcan SOURCES boards_vcan_test.cpp
  LIBS gazestab_icub_can gazestab_robot gazestab_config gazestab_tools_common gazestab_hal_can)
target_compile_definitions(icub_can_boards_vcan_test PRIVATE GAZESTAB_BOARDS_EXE="$<TARGET_FILE:gazestab-boards>")
add_dependencies(icub_can_boards_vcan_test gazestab-boards)
