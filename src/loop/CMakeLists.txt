add_library(gazestab_loop STATIC bus_load.cpp joint_feedback.cpp controller.cpp)
gazestab_warnings(gazestab_loop)
target_include_directories(gazestab_loop PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_loop PUBLIC
  gazestab_estimation gazestab_stabilization gazestab_kinematics gazestab_config
  gazestab_icub_can gazestab_xsens gazestab_hal_os)
# CanFrame and IoResult come from the hal header; the socket itself is not linked here.
target_include_directories(gazestab_loop PUBLIC ${PROJECT_SOURCE_DIR}/hal)
