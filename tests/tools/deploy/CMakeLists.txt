# `cmake --install` into a temporary prefix, then the installed daemon, tools and unit
# (systemd-analyze verify), install_verify_test.sh.
add_test(NAME Deploy.InstallsAndVerifiesTheUnit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_verify_test.sh ${PROJECT_BINARY_DIR} ${GAZESTAB_PROGRAMS})
set_tests_properties(Deploy.InstallsAndVerifiesTheUnit PROPERTIES LABELS unit TIMEOUT 120)
