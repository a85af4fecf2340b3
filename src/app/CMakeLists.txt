add_library(gazestab_app STATIC settings.cpp settings_schema.cpp hardware_transport.cpp imu_port.cpp cycle_log.cpp control_protocol.cpp control_server.cpp daemon.cpp
  timing_report.cpp timing_log_file.cpp
  identify.cpp service_notifier.cpp settings_paths.cpp system_check.cpp)
gazestab_warnings(gazestab_app)
target_include_directories(gazestab_app PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_app PUBLIC gazestab_loop gazestab_sim gazestab_identification gazestab_config
  gazestab_hal_can gazestab_hal_serial gazestab_hal_os gazestab_message fmt::fmt)

add_executable(gazestab main.cpp)
gazestab_warnings(gazestab)
target_link_libraries(gazestab PRIVATE gazestab_app gazestab_cli)
set_target_properties(gazestab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
