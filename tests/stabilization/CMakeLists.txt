gazestab_add_test(stabilization_test LABEL unit
  SOURCES stabilization_test.cpp
  LIBS gazestab_stabilization gazestab_estimation gazestab_kinematics gazestab_config)
# Own executable: it replaces the global operator new with a counting one.
gazestab_add_test(stabilization_allocation_test LABEL unit
  SOURCES allocation_test.cpp
  LIBS gazestab_stabilization gazestab_estimation gazestab_kinematics gazestab_config)
