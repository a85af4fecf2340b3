# gazestab_board_emulator: the head/torso motor-board firmware as pure logic (frames in, frames
# out, step_1ms()); reused by the in-process simulated head.
add_library(gazestab_board_emulator STATIC board_emulator.cpp)
gazestab_warnings(gazestab_board_emulator)
target_include_directories(gazestab_board_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gazestab_board_emulator PUBLIC gazestab_icub_can)
