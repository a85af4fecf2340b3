# gazestab_camera: the simulated left camera (ray-cast textured planes) and the optical-flow
# metrics (eq 17 and the authors' evaluator). gazestab-render: one frame pair and its flow, for
# humans. Tools/experiments only: OpenCV never reaches the control core.
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::OPENCV)
  # GLOBAL so that tests/camera and the simulator can name it too. Imported targets' include
  # directories are SYSTEM for consumers, so OpenCV's headers are outside our warning set.
  pkg_check_modules(OPENCV REQUIRED IMPORTED_TARGET GLOBAL opencv4)
endif()

add_library(gazestab_camera STATIC scene.cpp camera.cpp optical_flow.cpp)
gazestab_warnings(gazestab_camera)
target_include_directories(gazestab_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(gazestab_camera PUBLIC PkgConfig::OPENCV Eigen3::Eigen)

add_executable(gazestab-render render_main.cpp)
gazestab_warnings(gazestab-render)
target_link_libraries(gazestab-render PRIVATE gazestab_camera fmt::fmt)
set_target_properties(gazestab-render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
