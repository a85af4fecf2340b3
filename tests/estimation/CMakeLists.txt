gazestab_add_test(estimation_test LABEL unit
  SOURCES estimation_test.cpp
  LIBS gazestab_estimation gazestab_kinematics gazestab_config)
