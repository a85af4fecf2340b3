# gazestab_robot: the robot data model (joints, kinematic chains, limits, CAN layout) and the joint
# map built from it. Header only; the TOML loader that fills it is src/config.
add_library(gazestab_robot INTERFACE)
target_include_directories(gazestab_robot INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_robot INTERFACE gazestab_eigen gazestab_icub_can)
