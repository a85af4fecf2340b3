# The part the toolchain files share (set gazestab_triplet and CMAKE_SYSTEM_PROCESSOR first):
# Debian's cross g++ (g++-<triplet>) against the target's libraries installed by Debian
# multiarch (tools/cross-setup.sh ARCH: libfmt-dev:ARCH ... into /usr/lib/<triplet>; headers in
# /usr/include, which Debian's cross g++ searches itself, after its own /usr/<triplet>/include).
# Eigen and CLI11 are header-only and Architecture: all: their CMake packages in /usr/share are the
# host's, the same for every target.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${gazestab_triplet}-gcc)
set(CMAKE_CXX_COMPILER ${gazestab_triplet}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${gazestab_triplet})
# The cross libc and libstdc++ (libc6-dev-*-cross) first, then the host's tree, where
# CMAKE_LIBRARY_ARCHITECTURE makes find_library and find_package look in /usr/lib/<triplet> (never
# the host's /usr/lib/x86_64-linux-gnu).
set(CMAKE_FIND_ROOT_PATH /usr/${gazestab_triplet})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# GCC's notes on ABI changes of parameter passing between GCC releases (all code here is built by
# the one compiler).
set(CMAKE_CXX_FLAGS_INIT -Wno-psabi)
# Tests (add_test, gtest_discover_tests) run under qemu-user. The multiarch libc6:ARCH (pulled in
# by the libraries above) gives the dynamic loader and every shared library at their target paths
# (/lib/ld-linux-*.so, /usr/lib/<triplet>), so qemu needs no -L sysroot; -L /usr/<triplet> would mix
# the cross libc (link time) with a different libc6:ARCH build (run time).
string(REGEX REPLACE "^([a-z0-9]+)-.*" "\\1" gazestab_qemu_cpu ${gazestab_triplet})
if(gazestab_qemu_cpu MATCHES "^arm")
  set(gazestab_qemu_cpu arm)
endif()
find_program(gazestab_qemu qemu-${gazestab_qemu_cpu})
if(gazestab_qemu)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${gazestab_qemu})
endif()
