add_subdirectory(common)
add_subdirectory(kin)
add_subdirectory(mtx)
add_subdirectory(imu)
add_subdirectory(can)
add_subdirectory(boards)
if(GAZESTAB_HOST_TOOLS)
  add_subdirectory(sim)
endif()
add_subdirectory(identify)
add_subdirectory(faults)

# Every program of the project: linked with the version header (--version) and the command-line
# convention (src/common/cli.hpp), and installed in bin.
set(GAZESTAB_PROGRAMS gazestab gazestab-kin gazestab-mtx gazestab-imu gazestab-can gazestab-boards
  gazestab-identify-sweep gazestab-faults)
if(GAZESTAB_HOST_TOOLS)  # the simulator tools (OpenCV)
  list(APPEND GAZESTAB_PROGRAMS gazestab-sim gazestab-slip gazestab-adapt gazestab-render)
endif()
foreach(program IN LISTS GAZESTAB_PROGRAMS)
  target_link_libraries(${program} PRIVATE gazestab_version gazestab_cli)
endforeach()
# `programs`: what the package installs, without the tests (the cross presets build it, then cpack).
add_custom_target(programs)
add_dependencies(programs ${GAZESTAB_PROGRAMS})
set(GAZESTAB_PROGRAMS ${GAZESTAB_PROGRAMS} PARENT_SCOPE)
