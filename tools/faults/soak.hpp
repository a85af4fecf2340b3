// The soak (issue 12, Deliver 8): the daemon against gazestab-boards and gazestab-mtx on vcan0,
// this process the torso host (a +-10 deg/s torso yaw sway), with faults of the fault list
// injected at random (seeded) times; it measures per fault the time to the safe state (every
// head VELOCITY_MOVE zero, read off the bus) and to recovery (a non-zero command again), and
// reads the daemon's log lines, RSS and final counters. Driven by tools/soak.sh.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gazestab::faults {

struct SoakOptions {
  double minutes = 2.0;
  std::uint32_t seed = 1;
  std::string daemon_exe, boards_exe, mtx_exe;
  std::string robot_file;
  std::string base_settings;  ///< config/gazestab.toml
  std::string work_dir;       ///< settings, logs
  std::vector<std::string> kinds;  ///< fault kinds to draw from (empty: all)
  double slowdown = 1.0;      ///< the vcan path's (tests/common/vcan_path.hpp): timeouts scale by it
};

/// The fault kinds the soak can inject, in the report's order.
const std::vector<std::string>& soak_fault_kinds();

/// Runs the soak and prints its report on stdout; 0 when the daemon exited 0 with its summary
/// and every fault that needs a safe state got one and recovered, 1 otherwise, 2 on a set-up failure.
int run_soak(const SoakOptions& options);

}  // namespace gazestab::faults
