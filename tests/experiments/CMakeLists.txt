# Short versions of the paper's experiments (tools/sim/experiments.hpp): the ordering of the
# conditions, determinism, and the reports.
gazestab_add_test(experiments_test LABEL unit SOURCES experiments_test.cpp LIBS gazestab_experiments)
