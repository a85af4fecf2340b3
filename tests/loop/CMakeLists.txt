gazestab_add_test(loop_lockstep_test LABEL unit SOURCES lockstep_test.cpp LIBS gazestab_app fmt::fmt)
gazestab_add_test(loop_allocation_test LABEL unit SOURCES allocation_test.cpp LIBS gazestab_app)
