# gazestab-kin: kinematics of one pose as JSON (see main.cpp for the interface).
add_executable(gazestab-kin kin_main.cpp)
gazestab_warnings(gazestab-kin)
target_link_libraries(gazestab-kin PRIVATE gazestab_kinematics gazestab_config gazestab_tools_common fmt::fmt)
set_target_properties(gazestab-kin PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
