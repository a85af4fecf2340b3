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
  if(T_LABEL STREQUAL "unit")
    set_property(GLOBAL APPEND PROPERTY gazestab_unit_targets ${name})
  endif()
endfunction()

# gazestab_target_exe(<var> <target>): what a test spawns to run <target>: its file or, when
# cross-compiling, a script running it under CMAKE_CROSSCOMPILING_EMULATOR (a test under
# qemu-user cannot exec a target binary itself without binfmt_misc).
function(gazestab_target_exe var target)
  if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
    set(script ${PROJECT_BINARY_DIR}/emulated/${target})
    get_property(generated GLOBAL PROPERTY gazestab_emulated_${target})
    if(NOT generated)  # one script per target, whichever tests ask for it (CMake refuses two)
      list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator)
      file(GENERATE OUTPUT ${script}
           CONTENT "#!/bin/sh\nexec ${emulator} \"$<TARGET_FILE:${target}>\" \"$@\"\n"
           FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
      set_property(GLOBAL PROPERTY gazestab_emulated_${target} TRUE)
    endif()
    set(${var} ${script} PARENT_SCOPE)
  else()
    set(${var} $<TARGET_FILE:${target}> PARENT_SCOPE)
  endif()
endfunction()

foreach(dir hal drivers common config kinematics estimation stabilization sim identification loop app tools)
  add_subdirectory(${dir})
endforeach()
if(GAZESTAB_HOST_TOOLS)
  add_subdirectory(bench)
endif()
if(GAZESTAB_FUZZ)
  add_subdirectory(fuzz)
endif()
# unit_tests: every executable of the unit tests (and what they run), nothing else: what the
# cross presets build (cmake --build --preset aarch64).
get_property(unit_targets GLOBAL PROPERTY gazestab_unit_targets)
add_custom_target(unit_tests)
add_dependencies(unit_tests ${unit_targets})
