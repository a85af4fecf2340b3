# One test per unit of src/estimation.
gazestab_add_test(kff_test LABEL unit
  SOURCES kff_test.cpp
  LIBS gazestab_estimation gazestab_kinematics gazestab_config)
gazestab_add_test(ifb_test LABEL unit
  SOURCES ifb_test.cpp
  LIBS gazestab_estimation gazestab_kinematics gazestab_config)
gazestab_add_test(gyro_bias_test LABEL unit
  SOURCES gyro_bias_test.cpp
  LIBS gazestab_estimation gazestab_config)
gazestab_add_test(velocity_differentiator_test LABEL unit
  SOURCES velocity_differentiator_test.cpp
  LIBS gazestab_estimation gazestab_config)
gazestab_add_test(joint_response_model_test LABEL unit
  SOURCES joint_response_model_test.cpp
  LIBS gazestab_estimation)
gazestab_add_test(internal_model_test LABEL unit
  SOURCES internal_model_test.cpp
  LIBS gazestab_estimation gazestab_kinematics gazestab_config)
gazestab_add_test(estimator_test LABEL unit
  SOURCES estimator_test.cpp
  LIBS gazestab_estimation gazestab_kinematics gazestab_config)
gazestab_add_test(stability_guard_test LABEL unit
  SOURCES stability_guard_test.cpp
  LIBS gazestab_estimation)
gazestab_add_test(neck_adaptation_test LABEL unit
  SOURCES neck_adaptation_test.cpp
  LIBS gazestab_estimation gazestab_sim)
gazestab_add_test(sensing_latency_test LABEL unit
  SOURCES sensing_latency_test.cpp
  LIBS gazestab_estimation)
