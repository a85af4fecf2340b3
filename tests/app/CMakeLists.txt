add_test(NAME heaptrack_same_allocations_2s_8s
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/heaptrack_allocations.sh $<TARGET_FILE:gazestab>
          ${PROJECT_SOURCE_DIR}/config/sim.toml)
set_tests_properties(heaptrack_same_allocations_2s_8s PROPERTIES LABELS unit TIMEOUT 120)
gazestab_add_test(app_settings_test LABEL unit SOURCES settings_test.cpp LIBS gazestab_app)
