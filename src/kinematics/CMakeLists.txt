# gazestab_kinematics: DH forward kinematics, fixation point, J_E, J_TN and the IMU pose
# (real-time safe: fixed-size Eigen, no heap, no exceptions).
add_library(gazestab_kinematics STATIC head_kinematics.cpp)
gazestab_warnings(gazestab_kinematics)
target_include_directories(gazestab_kinematics PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_kinematics PUBLIC gazestab_eigen gazestab_robot)
