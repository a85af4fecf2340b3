# gazestab_can_text: one-line descriptions of iCub CAN frames (shared by gazestab-can and its test).
add_library(gazestab_can_text STATIC frame_text.cpp)
gazestab_warnings(gazestab_can_text)
target_include_directories(gazestab_can_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gazestab_can_text PUBLIC gazestab_icub_can gazestab_robot gazestab_tools_common PRIVATE fmt::fmt)

# gazestab-can: VELOCITY_MOVE / SET_CONTROL_MODE frames for cansend, and candump log decoding.
add_executable(gazestab-can can_main.cpp)
gazestab_warnings(gazestab-can)
target_link_libraries(gazestab-can PRIVATE gazestab_can_text gazestab_config fmt::fmt)
set_target_properties(gazestab-can PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
