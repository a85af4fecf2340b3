# gazestab_config: the TOML loader (toml++) for robot descriptions and settings. Start-up only,
# throws ConfigError; linked by src/app and the tools, never by the control path.
add_library(gazestab_config STATIC toml_reader.cpp robot_loader.cpp)
gazestab_warnings(gazestab_config)
target_include_directories(gazestab_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_config PUBLIC gazestab_robot tomlplusplus::tomlplusplus PRIVATE fmt::fmt)
