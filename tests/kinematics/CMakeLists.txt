gazestab_add_test(kinematics_test LABEL unit
  SOURCES head_kinematics_test.cpp
  LIBS gazestab_kinematics gazestab_config)

# Independent implementation (Orocos KDL + least squares), when liborocos-kdl-dev is installed.
find_package(orocos_kdl QUIET)
# Debian's orocos_kdl-config.cmake defines no imported target, only orocos_kdl_LIBRARIES.
if(orocos_kdl_FOUND)
  gazestab_add_test(kinematics_kdl_test LABEL unit
    SOURCES independent_kdl_test.cpp
    LIBS gazestab_kinematics gazestab_config ${orocos_kdl_LIBRARIES})
else()
  message(STATUS "gazestab: orocos_kdl not found, kinematics_kdl_test skipped")
endif()
