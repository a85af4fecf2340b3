# The command-line convention (docs/cli.md) through every program the build makes.
set(programs_args)
foreach(program IN LISTS GAZESTAB_PROGRAMS)
  gazestab_target_exe(program_exe ${program})
  list(APPEND programs_args "${program}=${program_exe}")
  set_property(GLOBAL APPEND PROPERTY gazestab_unit_targets ${program})
endforeach()
add_test(NAME CliConvention.EveryProgram
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_convention_test.sh ${PROJECT_SOURCE_DIR} ${programs_args})
set_tests_properties(CliConvention.EveryProgram PROPERTIES LABELS unit TIMEOUT 300)
