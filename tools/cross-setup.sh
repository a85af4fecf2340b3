#!/usr/bin/env bash
# tools/cross-setup.sh ARCH (arm64 | armhf): sets this Debian 12 machine up to cross-build gazestab
# for the head controller board (tools/toolchains/*.cmake, CMakePresets.json presets aarch64 and
# armhf) and to run its unit tests under qemu-user. Idempotent: adds the dpkg architecture only
# when missing, then tools/install-deps.sh with the packages below (apt-get only for missing ones).
#   host:   the cross g++ and qemu-user (no --add-architecture needed for libc/libstdc++: the
#           *-cross packages carry them in /usr/<triplet>).
#   ARCH:   the libraries the build links, Debian multiarch (dpkg --add-architecture ARCH):
#           libfmt-dev, libtomlplusplus-dev (both compiled libraries in Debian: libfmt.so.9,
#           libtomlplusplus.so.3), libgtest-dev and libgmock-dev (the tests).
#   none:   Eigen and CLI11 are header-only, Architecture: all (Multi-Arch: foreign): the host's
#           libeigen3-dev and libcli11-dev (tools/debian-packages.txt) serve every target.
#   not for the cross build: OpenCV (the simulated camera), Google Benchmark and Orocos KDL
#           (the benchmarks, the independent kinematics check): the cross presets configure with
#           GAZESTAB_HOST_TOOLS=OFF, which leaves those targets out (CMakeLists.txt).
set -euo pipefail
arch="${1:-}"
case "$arch" in
  arm64) triplet=aarch64-linux-gnu ;;
  armhf) triplet=arm-linux-gnueabihf ;;
  *) echo "usage: tools/cross-setup.sh arm64|armhf" >&2; exit 2 ;;
esac
host_packages=("g++-$triplet" qemu-user)
target_packages=(libfmt-dev libtomlplusplus-dev libgtest-dev libgmock-dev)

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if ! grep -qx "$arch" <<<"$(dpkg --print-foreign-architectures)"; then
  echo "cross-setup: dpkg --add-architecture $arch"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo dpkg --add-architecture "$arch"
fi
exec "$here/install-deps.sh" "${host_packages[@]}" "${target_packages[@]/%/:$arch}"
