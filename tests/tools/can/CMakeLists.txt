gazestab_add_test(icub_can_frame_text_test LABEL unit SOURCES frame_text_test.cpp LIBS gazestab_can_text gazestab_config)

# The gazestab-can command line as others use it.
set_property(GLOBAL APPEND PROPERTY gazestab_unit_targets gazestab-can)
add_test(NAME GazestabCan.VelocityWorkedExample
  COMMAND gazestab-can velocity --robot ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml eyes_version 10)
set_tests_properties(GazestabCan.VelocityWorkedExample PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "^003#1CB0050100\n$")
add_test(NAME GazestabCan.UnknownJointRefusedListingNames
  COMMAND gazestab-can velocity --robot ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml left_pan 10)
set_tests_properties(GazestabCan.UnknownJointRefusedListingNames PROPERTIES LABELS unit WILL_FAIL TRUE)
gazestab_target_exe(can_exe gazestab-can)
add_test(NAME GazestabCan.UnknownJointMessage
  COMMAND sh -c "${can_exe} velocity --robot ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml left_pan 10 2>&1; true")
set_tests_properties(GazestabCan.UnknownJointMessage PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "unknown joint 'left_pan'; valid joints: torso_yaw, .*eyes_vergence")
add_test(NAME GazestabCan.DecodeReportsEveryKindAndEverySkippedLine
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/decode_cli_test.sh ${can_exe} ${PROJECT_SOURCE_DIR}/config/robots/icub-v2.toml)
set_tests_properties(GazestabCan.DecodeReportsEveryKindAndEverySkippedLine PROPERTIES LABELS unit)
