add_subdirectory(xsens_mt)
add_subdirectory(icub_can)
