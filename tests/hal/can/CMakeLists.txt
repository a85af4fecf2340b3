# hal/can tests. unit: no bus needed. vcan: real SocketCAN on vcan0/vcan1 plus can-utils;
# they fail (not skip) without vcan0 -- run: tools/vcan.sh ctest --test-dir <build> -L "^vcan$"
gazestab_add_test(can_socket_unit_test LABEL unit
  SOURCES can_socket_unit_test.cpp LIBS gazestab_hal_can)
gazestab_add_test(can_socket_vcan_test LABEL vcan
  SOURCES can_socket_vcan_test.cpp LIBS gazestab_hal_can)
