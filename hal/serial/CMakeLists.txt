# termios serial port and pseudo-terminal pairs (for device emulators).
add_library(gazestab_hal_serial STATIC serial_port.cpp)
target_include_directories(gazestab_hal_serial PUBLIC ${PROJECT_SOURCE_DIR}/hal)
target_link_libraries(gazestab_hal_serial PRIVATE fmt::fmt)
gazestab_warnings(gazestab_hal_serial)
