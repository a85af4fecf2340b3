# The experiments' tools: the simulated camera and the conditions of gazestab-sim / gazestab-slip.
add_subdirectory(camera)
gazestab_add_test(experiments_test LABEL unit SOURCES experiments_test.cpp LIBS gazestab_experiments)
gazestab_add_test(wall_flow_test LABEL unit SOURCES wall_flow_test.cpp LIBS gazestab_experiments)
# tools/sim/robustness.py --only spread on one seed: a verdict per target, and a failing slip
# binary fails it.
add_test(NAME Robustness.PrintsTheSpreadTargetsAndFailsWithoutSlip
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robustness_test.sh ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:gazestab-slip>)
set_tests_properties(Robustness.PrintsTheSpreadTargetsAndFailsWithoutSlip PROPERTIES LABELS unit TIMEOUT 120)
