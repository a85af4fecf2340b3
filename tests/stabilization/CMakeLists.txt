gazestab_add_test(stabilization_test LABEL unit
  SOURCES stabilization_test.cpp
  LIBS gazestab_stabilization gazestab_estimation gazestab_kinematics gazestab_config)
target_include_directories(stabilization_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
