add_subdirectory(common)
add_subdirectory(config)
add_subdirectory(kinematics)
# Directories still being written by their owners appear once their CMakeLists.txt exists.
foreach(dir estimation stabilization sim motion loop app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
