# Xsens MT driver tests. unit: pure codec/parser/state machine; pty: over a pseudo-terminal.
gazestab_add_test(test_xsens_mt_golden LABEL unit SOURCES test_mt_golden.cpp LIBS gazestab_xsens)
gazestab_add_test(test_xsens_mt_parser LABEL unit SOURCES test_mt_parser.cpp LIBS gazestab_xsens)
gazestab_add_test(test_xsens_mt_data LABEL unit SOURCES test_mt_data.cpp LIBS gazestab_xsens)
gazestab_add_test(test_xsens_mt_config LABEL unit SOURCES test_mt_config.cpp LIBS gazestab_xsens)
