# Cross-compiling for a 32-bit ARM (armhf: ARMv7-A, VFPv3-D16, Thumb-2) head controller board with
# Debian's cross g++:
#   tools/cross-setup.sh armhf
#   cmake --preset armhf && cmake --build --preset armhf [&& ctest --preset armhf]
set(gazestab_triplet arm-linux-gnueabihf)
set(CMAKE_SYSTEM_PROCESSOR armv7l)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
