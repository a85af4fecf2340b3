# src/common: the command-line convention every program shares, all_finite (the helpers beside this
# file are the other tests' own).
gazestab_add_test(common_cli_test LABEL unit SOURCES cli_test.cpp LIBS gazestab_cli gazestab_config)
gazestab_add_test(common_finite_test LABEL unit SOURCES finite_test.cpp LIBS gazestab_eigen)
