gazestab_add_test(kinematics_test LABEL unit
  SOURCES head_kinematics_test.cpp
  LIBS gazestab_kinematics gazestab_config)

# Independent implementation (Orocos KDL + least squares). liborocos-kdl-dev is in
# tools/debian-packages.txt; a missing KDL is a configure error, not a silently skipped test.
# A host tool (GAZESTAB_HOST_TOOLS): the cross builds have no KDL for the target.
if(GAZESTAB_HOST_TOOLS)
  find_package(orocos_kdl REQUIRED)
  # Debian's orocos_kdl-config.cmake defines no imported target, only orocos_kdl_LIBRARIES.
  gazestab_add_test(kinematics_kdl_test LABEL unit
    SOURCES independent_kdl_test.cpp
    LIBS gazestab_kinematics gazestab_config ${orocos_kdl_LIBRARIES})
endif()
