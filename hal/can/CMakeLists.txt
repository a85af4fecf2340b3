# gazestab_hal_can_frame: CanFrame, CanBusStatus, IoResult (hal/can/can_frame.hpp), the plain types
# the protocol and control layers share; header only.
add_library(gazestab_hal_can_frame INTERFACE)
target_include_directories(gazestab_hal_can_frame INTERFACE ${PROJECT_SOURCE_DIR}/hal)

# gazestab_hal_can: SocketCAN raw socket (hal/can/can_socket.hpp). Links only the C/C++ runtime.
add_library(gazestab_hal_can STATIC can_socket.cpp can_link.cpp)
target_link_libraries(gazestab_hal_can PUBLIC gazestab_hal_can_frame)
gazestab_warnings(gazestab_hal_can)
set_target_properties(gazestab_hal_can PROPERTIES POSITION_INDEPENDENT_CODE ON)
