// How much slower the vcan path that tools/vcan.sh took runs a test's processes, so that the vcan
// tests scale their timing margins to the path instead of loosening them everywhere.
#pragma once

#include <cstdlib>
#include <string_view>

namespace gazestab::test {

/// 1 on the host's own vcan, KVM and user-mode Linux (the margins were tuned there); 2 under
/// QEMU's software emulation (GAZESTAB_VCAN_PATH=tcg), where CPU-bound code is 5-7x slower and a
/// process takes 33-60 ms to start. Scale deadlines and timeouts by it, divide rate floors by it.
inline double vcan_slowdown() {
  const char* path = std::getenv("GAZESTAB_VCAN_PATH");
  return path != nullptr && std::string_view(path) == "tcg" ? 2.0 : 1.0;
}

/// `ms` scaled for this path.
inline int vcan_ms(int ms) { return static_cast<int>(ms * vcan_slowdown()); }

}  // namespace gazestab::test
