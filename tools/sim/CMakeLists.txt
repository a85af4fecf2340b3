# The simulated camera (gazestab_camera) and the paper's experiments in lockstep simulation:
# gazestab_experiments (conditions, runs, reports), gazestab-sim (the CLI) and gazestab-slip
# (the same conditions without the camera, for seed sweeps), gazestab-adapt (the model
# adaptation against time, CSV).
add_subdirectory(camera)

add_library(gazestab_experiments STATIC experiments.cpp report.cpp slip.cpp wall_flow.cpp)
gazestab_warnings(gazestab_experiments)
target_include_directories(gazestab_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gazestab_experiments PUBLIC gazestab_app gazestab_camera fmt::fmt Threads::Threads)

foreach(tool sim slip adapt)
  add_executable(gazestab-${tool} ${tool}_main.cpp)
  gazestab_warnings(gazestab-${tool})
  target_link_libraries(gazestab-${tool} PRIVATE gazestab_experiments)
  set_target_properties(gazestab-${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
