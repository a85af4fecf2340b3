# hal/os tests (unit): the service manager's notify socket, watchdog interval and journal stream, the
# Unix stream sockets, the process's memory, threads with a sized stack.
gazestab_add_test(service_manager_test LABEL unit SOURCES service_manager_test.cpp LIBS gazestab_hal_os)
gazestab_add_test(unix_stream_test LABEL unit SOURCES unix_stream_test.cpp LIBS gazestab_hal_os)
gazestab_add_test(process_memory_test LABEL unit SOURCES process_memory_test.cpp LIBS gazestab_hal_os)
gazestab_add_test(cpu_latency_test LABEL unit SOURCES cpu_latency_test.cpp LIBS gazestab_hal_os)
gazestab_add_test(thread_test LABEL unit SOURCES thread_test.cpp LIBS gazestab_hal_os)
