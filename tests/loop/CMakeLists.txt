gazestab_add_test(loop_lockstep_test LABEL unit SOURCES lockstep_test.cpp LIBS gazestab_app fmt::fmt)
gazestab_add_test(loop_allocation_test LABEL unit SOURCES allocation_test.cpp LIBS gazestab_app)
gazestab_add_test(loop_board_lifecycle_test LABEL unit SOURCES board_lifecycle_test.cpp LIBS gazestab_loop)
gazestab_add_test(loop_head_io_test LABEL unit SOURCES head_io_test.cpp LIBS gazestab_app)
