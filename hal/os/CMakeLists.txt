add_library(gazestab_hal_os STATIC clock.cpp rt_thread.cpp thread.cpp service_manager.cpp executable.cpp
  system_probe.cpp unix_stream.cpp process_memory.cpp cpu_latency.cpp)
gazestab_warnings(gazestab_hal_os)
target_include_directories(gazestab_hal_os PUBLIC ${PROJECT_SOURCE_DIR}/hal)
target_link_libraries(gazestab_hal_os PUBLIC Threads::Threads)
