# The can-utils text formats shared by the tools.
gazestab_add_test(icub_can_candump_format_test LABEL unit SOURCES candump_format_test.cpp LIBS gazestab_tools_common)
