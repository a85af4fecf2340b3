# Cross-compiling for an aarch64 (arm64) head controller board with Debian's cross g++:
#   tools/cross-setup.sh arm64          # g++-aarch64-linux-gnu, qemu-user, the arm64 libraries
#   cmake --preset aarch64 && cmake --build --preset aarch64 && ctest --preset aarch64
# or by hand: cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=tools/toolchains/aarch64-linux-gnu.cmake
set(gazestab_triplet aarch64-linux-gnu)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
