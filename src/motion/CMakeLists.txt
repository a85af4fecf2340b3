add_library(gazestab_motion STATIC torso_motion.cpp)
gazestab_warnings(gazestab_motion)
target_include_directories(gazestab_motion PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_motion PUBLIC gazestab_config)
