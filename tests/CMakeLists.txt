# ctest labels: unit (pure, fast), pty (over a pseudo-terminal), vcan (real SocketCAN; run inside
# tools/vcan.sh by tools/test.sh), vcan_paths (tools/vcan.sh's guests, run from the host). gazestab_add_test(<name> LABEL <label> SOURCES ... LIBS ...)
function(gazestab_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  gazestab_warnings(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/tools/common)
  target_compile_definitions(${name} PRIVATE
    GAZESTAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GAZESTAB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 30)
endfunction()

foreach(dir hal drivers config kinematics estimation stabilization sim identification loop app tools bench)
  add_subdirectory(${dir})
endforeach()
if(GAZESTAB_FUZZ)
  add_subdirectory(fuzz)
endif()
