cmake_minimum_required(VERSION 3.25)
project(gazestab VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Nothing reads errno after a math call: sqrt and the like compile to their instruction without
# the errno branch (the same results; docs/performance.md, "Compiler flags").
add_compile_options(-fno-math-errno)

option(GAZESTAB_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(GAZESTAB_BUILD_TESTS "Build the test suite" ON)
# Off in the cross presets (CMakePresets.json aarch64, armhf): what runs only on the development
# host and needs libraries tools/cross-setup.sh does not install for the target: the simulator
# tools with the camera (OpenCV), the benchmarks (Google Benchmark), the independent kinematics
# check (Orocos KDL), the heaptrack, vcan-runner and layering tests.
option(GAZESTAB_HOST_TOOLS "Build the development host's tools and their tests" ON)

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)
include(cmake/Version.cmake)

# The control core (hal/, drivers/, src/) links only these and the C/C++ runtime.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Threads REQUIRED)
# Command lines of the daemon and the tools.
find_package(CLI11 REQUIRED)

# Every target that includes Eigen links gazestab_eigen: EIGEN_RUNTIME_NO_MALLOC with an
# eigen_assert that stays active in Release, so a heap allocation inside the loop aborts.
add_library(gazestab_eigen INTERFACE)
target_link_libraries(gazestab_eigen INTERFACE Eigen3::Eigen)
target_compile_definitions(gazestab_eigen INTERFACE EIGEN_RUNTIME_NO_MALLOC EIGEN_NO_AUTOMATIC_RESIZING)
target_compile_options(gazestab_eigen INTERFACE
  "SHELL:-include ${CMAKE_CURRENT_SOURCE_DIR}/src/common/eigen_config.hpp")
target_include_directories(gazestab_eigen INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(src)
add_subdirectory(tools)

if(GAZESTAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

include(cmake/Install.cmake)
