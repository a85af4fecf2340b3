# Simulated camera and optical-flow metric (tools/sim/camera).
add_executable(camera_test camera_test.cpp optical_flow_test.cpp)
gazestab_warnings(camera_test)
target_link_libraries(camera_test PRIVATE gazestab_camera GTest::gtest GTest::gtest_main)
gtest_discover_tests(camera_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
