add_library(gazestab_config STATIC toml_reader.cpp robot_description.cpp)
gazestab_warnings(gazestab_config)
target_include_directories(gazestab_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_config PUBLIC gazestab_eigen tomlplusplus::tomlplusplus PRIVATE fmt::fmt)
