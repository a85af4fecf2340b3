# gazestab_board_emulator: the head/torso motor-board firmware as pure logic (frames in, frames
# out, step_1ms()); reused by the in-process simulated head.
add_library(gazestab_board_emulator STATIC board_emulator.cpp)
gazestab_warnings(gazestab_board_emulator)
target_include_directories(gazestab_board_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gazestab_board_emulator PUBLIC gazestab_icub_can)

# gazestab-boards: the emulator on a SocketCAN interface with a 1 ms absolute-deadline loop.
add_executable(gazestab-boards main.cpp)
gazestab_warnings(gazestab-boards)
target_link_libraries(gazestab-boards PRIVATE gazestab_board_emulator gazestab_hal_can gazestab_config fmt::fmt CLI11::CLI11)
set_target_properties(gazestab-boards PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
