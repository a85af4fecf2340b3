# gazestab-mtx: Xsens MTx emulator on a pseudo-terminal (tests, bench work).
add_library(gazestab_uart_resample STATIC uart_resample.cpp)
target_include_directories(gazestab_uart_resample PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
gazestab_warnings(gazestab_uart_resample)
add_executable(gazestab-mtx mtx_main.cpp)
target_link_libraries(gazestab-mtx PRIVATE gazestab_xsens gazestab_hal_serial gazestab_uart_resample fmt::fmt)
set_target_properties(gazestab-mtx PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
gazestab_warnings(gazestab-mtx)
