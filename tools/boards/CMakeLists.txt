# gazestab-boards: the board firmware emulator (src/sim/board_emulator.hpp) on a SocketCAN
# interface with a 1 ms absolute-deadline loop.
add_executable(gazestab-boards boards_main.cpp)
gazestab_warnings(gazestab-boards)
target_link_libraries(gazestab-boards PRIVATE gazestab_board_emulator gazestab_hal_can gazestab_config gazestab_tools_common fmt::fmt)
set_target_properties(gazestab-boards PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
