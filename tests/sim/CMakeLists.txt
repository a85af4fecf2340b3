# Simulated head plant tests (pure, deterministic, no timed assertions).
gazestab_add_test(sim_joint_plant_test LABEL unit SOURCES joint_plant_test.cpp LIBS gazestab_sim gazestab_config)
gazestab_add_test(sim_head_test LABEL unit SOURCES sim_head_test.cpp LIBS gazestab_sim gazestab_config)
gazestab_add_test(sim_no_heap_test LABEL unit SOURCES no_heap_test.cpp LIBS gazestab_sim gazestab_config)
gazestab_add_test(icub_can_board_emulator_test LABEL unit SOURCES board_emulator_test.cpp LIBS gazestab_board_emulator gazestab_config)
gazestab_add_test(icub_can_board_emulator_noalloc_test LABEL unit SOURCES board_emulator_noalloc_test.cpp
  LIBS gazestab_board_emulator gazestab_config)
