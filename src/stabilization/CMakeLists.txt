# gazestab_stabilization: neck and eye velocity references from the fixation-point velocity
# (decoupled eq 16, full eq 15 with damped least squares, eyes only), integral neck law,
# position hold and limits. Real-time safe: fixed-size Eigen, no heap, no exceptions.
add_library(gazestab_stabilization STATIC dls.cpp laws.cpp limits.cpp stabilizer.cpp)
gazestab_warnings(gazestab_stabilization)
target_include_directories(gazestab_stabilization PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_stabilization PUBLIC gazestab_fixation_velocity gazestab_kinematics
  gazestab_robot gazestab_eigen)
