# gazestab-kin end to end against the library.
gazestab_add_test(gazestab_kin_cli_test LABEL unit
  SOURCES gazestab_kin_cli_test.cpp
  LIBS gazestab_kinematics gazestab_config)
gazestab_target_exe(kin_exe gazestab-kin)
target_compile_definitions(gazestab_kin_cli_test PRIVATE GAZESTAB_KIN_EXE="${kin_exe}")
add_dependencies(gazestab_kin_cli_test gazestab-kin)
