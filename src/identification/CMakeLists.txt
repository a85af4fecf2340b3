# gazestab_identification: the plant identification's math (excitation design, response fits,
# cross-correlation, trust); pure, no I/O. Offline code: allocates, never in the control loop.
add_library(gazestab_identification STATIC excitation.cpp response_fit.cpp lag.cpp joint_identification.cpp
  torso_fit.cpp)
gazestab_warnings(gazestab_identification)
target_include_directories(gazestab_identification PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_identification PUBLIC gazestab_eigen fmt::fmt)
