# gazestab-imu: dump a live MTx / decode a raw MT capture, one JSON object per line.
add_executable(gazestab-imu imu_main.cpp)
target_link_libraries(gazestab-imu PRIVATE gazestab_xsens gazestab_hal_serial gazestab_hal_os fmt::fmt)
set_target_properties(gazestab-imu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
gazestab_warnings(gazestab-imu)
