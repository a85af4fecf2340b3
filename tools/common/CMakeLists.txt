# gazestab_tools_common: the can-utils text formats (candump -L log lines, cansend frames) and
# the joint-limit check of typed angles, shared by the command-line tools.
add_library(gazestab_tools_common STATIC candump_format.cpp joint_limits.cpp)
gazestab_warnings(gazestab_tools_common)
target_include_directories(gazestab_tools_common PUBLIC ${PROJECT_SOURCE_DIR}/tools/common)
target_link_libraries(gazestab_tools_common PUBLIC gazestab_hal_can_frame gazestab_robot PRIVATE fmt::fmt)
