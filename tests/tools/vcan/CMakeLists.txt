# tools/vcan.sh. unit: the XSAVE padding shim and the runner's refusals, no VM. vcan: the runner's
# native path, run inside a guest by tools/test.sh like every vcan test. vcan_paths: each guest
# path forced with VCAN_PATH, so on the host (tools/test.sh runs them there, one at a time);
# kvm is skipped, naming the reason, where it is not available; uml and tcg must work anywhere.
enable_language(C)
set(vcan_dir ${PROJECT_SOURCE_DIR}/tools/vcan)
set(c_warnings -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion $<$<BOOL:${GAZESTAB_WERROR}>:-Werror>)
add_library(vcan_xstate_pad MODULE ${vcan_dir}/xstate_pad.c)
target_compile_options(vcan_xstate_pad PRIVATE ${c_warnings})
target_link_libraries(vcan_xstate_pad PRIVATE ${CMAKE_DL_LIBS})
add_executable(vcan_xstate_size ${vcan_dir}/xstate_size.c)
target_compile_options(vcan_xstate_size PRIVATE ${c_warnings})

gazestab_add_test(vcan_xstate_pad_test LABEL unit SOURCES xstate_pad_test.cpp LIBS ${CMAKE_DL_LIBS})
target_compile_definitions(vcan_xstate_pad_test PRIVATE
  GAZESTAB_XSTATE_PAD_SO="$<TARGET_FILE:vcan_xstate_pad>" GAZESTAB_XSTATE_SIZE_EXE="$<TARGET_FILE:vcan_xstate_size>")
add_dependencies(vcan_xstate_pad_test vcan_xstate_pad vcan_xstate_size)

set(vcan ${PROJECT_SOURCE_DIR}/tools/vcan.sh)
add_test(NAME VcanRunner.BogusPathRefused COMMAND env VCAN_PATH=bogus ${vcan} true)
set_tests_properties(VcanRunner.BogusPathRefused PROPERTIES LABELS unit WILL_FAIL TRUE)
add_test(NAME VcanRunner.BogusPathMessage COMMAND sh -c "VCAN_PATH=bogus ${vcan} true 2>&1; echo status $?")
set_tests_properties(VcanRunner.BogusPathMessage PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "^vcan: VCAN_PATH='bogus' is none of native, uml, kvm, tcg\nstatus 125\n$")
add_test(NAME VcanRunner.NoCommandShowsUsage COMMAND sh -c "${vcan} 2>&1; echo status $?")
set_tests_properties(VcanRunner.NoCommandShowsUsage PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "^vcan.sh CMD \\[ARGS...\\].*status 2\n$")

set(runner_test ${CMAKE_CURRENT_SOURCE_DIR}/vcan_runner_test.sh)
set(cases status output cwd_env timeout frame)
foreach(path native uml uml+shim kvm tcg)
  set(path_cases ${cases})
  if(path STREQUAL "uml")
    list(APPEND path_cases shim)
  elseif(path STREQUAL "uml+shim")
    set(path_cases status frame)
  endif()
  set(label vcan_paths)
  if(path STREQUAL "native")
    set(label vcan)
  endif()
  foreach(case ${path_cases})
    add_test(NAME VcanRunner.${path}.${case} COMMAND ${runner_test} ${path} ${case})
    set_tests_properties(VcanRunner.${path}.${case} PROPERTIES LABELS ${label} SKIP_RETURN_CODE 77
      ENVIRONMENT XSTATE_SIZE_EXE=$<TARGET_FILE:vcan_xstate_size> TIMEOUT 120)
  endforeach()
endforeach()

# tools/vcan-demo.sh with config/vcan.toml, commanded through the control socket (vcan: inside a guest).
add_test(NAME VcanDemo.BusDaemonAndControlSocket
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_demo_test.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:gazestab>)
set_tests_properties(VcanDemo.BusDaemonAndControlSocket PROPERTIES LABELS vcan TIMEOUT 120)
