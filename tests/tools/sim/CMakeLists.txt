# The experiments' tools: the simulated camera and the conditions of gazestab-sim / gazestab-slip.
add_subdirectory(camera)
gazestab_add_test(experiments_test LABEL unit SOURCES experiments_test.cpp LIBS gazestab_experiments)
