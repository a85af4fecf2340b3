gazestab_add_test(kinematics_test LABEL unit
  SOURCES head_kinematics_test.cpp
  LIBS gazestab_kinematics gazestab_config)
