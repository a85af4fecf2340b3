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

# Every program of the project: linked with the version header (--version) and installed in bin.
set(GAZESTAB_PROGRAMS gazestab gazestab-kin gazestab-mtx gazestab-imu gazestab-can gazestab-boards
  gazestab-sim gazestab-slip gazestab-adapt gazestab-render gazestab-identify-sweep gazestab-faults)
foreach(program IN LISTS GAZESTAB_PROGRAMS)
  target_link_libraries(${program} PRIVATE gazestab_version)
endforeach()
set(GAZESTAB_PROGRAMS ${GAZESTAB_PROGRAMS} PARENT_SCOPE)
