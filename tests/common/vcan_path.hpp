// How much slower the vcan path that tools/vcan.sh took runs a test's processes, so that the vcan
// tests scale their timing margins to the path instead of loosening them everywhere.
#pragma once

#include <cstdlib>
#include <string_view>

namespace gazestab::test {

/// 1 on the host's own vcan and under KVM; 2 under QEMU's software emulation (tcg: CPU-bound
/// code 5-7x slower, a process start 33-60 ms) and user-mode Linux (uml: every guest context
/// switch is a host ptrace round trip, so a loaded host starves its processes for 100s of ms).
/// Scale deadlines and timeouts by it, divide rate floors by it.
inline double vcan_slowdown() {
  const char* path = std::getenv("GAZESTAB_VCAN_PATH");
  if (path == nullptr) return 1.0;
  const std::string_view p(path);
  return p == "tcg" || p == "uml" ? 2.0 : 1.0;
}

/// `ms` scaled for this path.
inline int vcan_ms(int ms) { return static_cast<int>(ms * vcan_slowdown()); }

}  // namespace gazestab::test
