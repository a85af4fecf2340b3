gazestab_add_test(loop_lockstep_test LABEL unit SOURCES lockstep_test.cpp LIBS gazestab_app fmt::fmt)
