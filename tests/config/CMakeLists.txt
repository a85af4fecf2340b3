gazestab_add_test(config_test LABEL unit SOURCES robot_description_test.cpp include_test.cpp toml_screen_test.cpp LIBS gazestab_config)
