# libFuzzer targets (GAZESTAB_FUZZ=ON, clang; cmake/Sanitizers.cmake). Each fuzz_<name> has its
# seed corpus in tests/fuzz/<name>/; tools/fuzz.sh runs them long, tools/test.sh briefly.
function(gazestab_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${name} ${F_SOURCES})
  gazestab_warnings(fuzz_${name})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
endfunction()

gazestab_add_fuzzer(mt_stream SOURCES fuzz_mt_stream.cpp LIBS gazestab_xsens)
gazestab_add_fuzzer(can_frame SOURCES fuzz_can_frame.cpp LIBS gazestab_loop gazestab_config)
gazestab_add_fuzzer(settings SOURCES fuzz_settings.cpp LIBS gazestab_app)
gazestab_add_fuzzer(robot_description SOURCES fuzz_robot_description.cpp LIBS gazestab_config)
gazestab_add_fuzzer(candump SOURCES fuzz_candump.cpp LIBS gazestab_tools_common)
foreach(target fuzz_settings fuzz_robot_description fuzz_can_frame)
  target_compile_definitions(${target} PRIVATE GAZESTAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
