gazestab_add_test(icub_can_codec_test LABEL unit SOURCES icub_can_codec_test.cpp LIBS gazestab_icub_can)
gazestab_add_test(icub_can_candump_format_test LABEL unit SOURCES candump_format_test.cpp LIBS gazestab_tools_common)
gazestab_add_test(icub_can_board_emulator_test LABEL unit SOURCES board_emulator_test.cpp LIBS gazestab_board_emulator)
gazestab_add_test(icub_can_boards_vcan_test LABEL vcan SOURCES boards_vcan_test.cpp
  LIBS gazestab_icub_can gazestab_tools_common gazestab_hal_can)
target_compile_definitions(icub_can_boards_vcan_test PRIVATE GAZESTAB_BOARDS_EXE="$<TARGET_FILE:gazestab-boards>")
add_dependencies(icub_can_boards_vcan_test gazestab-boards)
gazestab_add_test(icub_can_frame_text_test LABEL unit SOURCES frame_text_test.cpp LIBS gazestab_can_text)

# The gazestab-can command line as others use it.
add_test(NAME GazestabCan.VelocityWorkedExample
  COMMAND gazestab-can velocity --robot ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml eyes_version 10)
set_tests_properties(GazestabCan.VelocityWorkedExample PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "^003#1CB0050100\n$")
add_test(NAME GazestabCan.UnknownJointRefusedListingNames
  COMMAND gazestab-can velocity --robot ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml left_pan 10)
set_tests_properties(GazestabCan.UnknownJointRefusedListingNames PROPERTIES LABELS unit WILL_FAIL TRUE)
add_test(NAME GazestabCan.UnknownJointMessage
  COMMAND sh -c "$<TARGET_FILE:gazestab-can> velocity --robot ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml left_pan 10 2>&1; true")
set_tests_properties(GazestabCan.UnknownJointMessage PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "unknown joint 'left_pan'; valid joints: torso_yaw, .*eyes_vergence")
gazestab_add_test(icub_can_board_emulator_noalloc_test LABEL unit SOURCES board_emulator_noalloc_test.cpp
  LIBS gazestab_board_emulator)
