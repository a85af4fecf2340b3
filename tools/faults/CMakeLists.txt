# gazestab_faults: the torso host's view of the bus and the hostile traffic, shared by the fault
# tests (tests/app, label faults) and the soak driver gazestab-faults (tools/soak.sh).
add_library(gazestab_faults STATIC bus_view.cpp injectors.cpp settings_text.cpp)
gazestab_warnings(gazestab_faults)
target_include_directories(gazestab_faults PUBLIC ${PROJECT_SOURCE_DIR}/tools/faults)
target_link_libraries(gazestab_faults PUBLIC gazestab_hal_can gazestab_icub_can gazestab_robot gazestab_tools_common)
# gazestab-faults soak: the soak driver of tools/soak.sh.
add_executable(gazestab-faults faults_main.cpp soak.cpp)
gazestab_warnings(gazestab-faults)
target_link_libraries(gazestab-faults PRIVATE gazestab_faults gazestab_config)
set_target_properties(gazestab-faults PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
