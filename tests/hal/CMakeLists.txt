add_subdirectory(can)
add_subdirectory(os)
