# gazestab_hal_can: SocketCAN raw socket (hal/can/can_socket.hpp). Links only the C/C++ runtime.
add_library(gazestab_hal_can STATIC can_socket.cpp)
target_include_directories(gazestab_hal_can PUBLIC ${PROJECT_SOURCE_DIR}/hal)
gazestab_warnings(gazestab_hal_can)
set_target_properties(gazestab_hal_can PROPERTIES POSITION_INDEPENDENT_CODE ON)
