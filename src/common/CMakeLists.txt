add_library(gazestab_common STATIC eigen_assert.cpp)
gazestab_warnings(gazestab_common)
target_include_directories(gazestab_common PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_common PRIVATE gazestab_message)
target_link_libraries(gazestab_eigen INTERFACE gazestab_common)

# gazestab_message: every line the daemon says, with the journal's priority prefix.
add_library(gazestab_message STATIC message.cpp)
gazestab_warnings(gazestab_message)
target_include_directories(gazestab_message PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_message PUBLIC fmt::fmt PRIVATE gazestab_hal_os)

# gazestab_cli: the command-line convention every program shares (cli.hpp, docs/cli.md).
add_library(gazestab_cli STATIC cli.cpp)
gazestab_warnings(gazestab_cli)
target_include_directories(gazestab_cli PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_cli PUBLIC CLI11::CLI11 PRIVATE gazestab_message gazestab_version fmt::fmt)
