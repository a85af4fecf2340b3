# gazestab_config: the TOML loader (toml++) for robot descriptions and settings. Start-up only,
# throws ConfigError; linked by src/app and the tools, never by the control path.
add_library(gazestab_config STATIC toml_reader.cpp robot_loader.cpp)
gazestab_warnings(gazestab_config)
target_include_directories(gazestab_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_config PUBLIC gazestab_robot PRIVATE fmt::fmt)
if(GAZESTAB_TOML_FROM_SOURCE)
  # toml++'s implementation in our own translation unit (cmake/Sanitizers.cmake says why).
  target_sources(gazestab_config PRIVATE toml_implementation.cpp)
  target_include_directories(gazestab_config SYSTEM PUBLIC
    $<TARGET_PROPERTY:tomlplusplus::tomlplusplus,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(gazestab_config PUBLIC TOML_HEADER_ONLY=0)
else()
  target_link_libraries(gazestab_config PUBLIC tomlplusplus::tomlplusplus)
endif()
