// The daemon around the loop: transport, controller, RT thread, the non-blocking log, the
// safe state at exit. `gazestab run` and `gazestab bench-loop` both go through run_daemon().
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "app/settings.hpp"
#include "loop/controller.hpp"
#include "loop/fixed_rate.hpp"
#include "os/process_memory.hpp"

namespace gazestab::app {

struct RunOptions {
  std::optional<double> duration_s;   ///< stop after this long; none = until SIGINT/SIGTERM
  bool print_summary_lines = true;    ///< the once-a-second line
};

/// Memory at the loop's end, and the page faults after its first second (none for a shorter
/// run): the loop touches no new page once running.
struct MemoryReport {
  hal::ResidentSet resident;
  std::optional<hal::PageFaults> process_faults_after_1s;  ///< every thread of the process
  std::optional<hal::PageFaults> control_faults_after_1s;  ///< the control thread alone
  std::size_t controller_bytes = sizeof(loop::GazeController);  ///< the controller's state
  std::size_t control_stack_used_bytes = 0;        ///< the deepest the control thread's stack went
  std::size_t control_stack_prefaulted_bytes = 0;  ///< the part of it touched before the first cycle
};

struct RunResult {
  loop::LoopTiming timing;
  loop::ControllerCounters counters;
  std::uint64_t log_dropped = 0;      ///< records the log ring had no room for
  hal::CanBusStatus can{};            ///< the bus at exit: error frames, drops, TX refusals
  loop::Phase final_phase = loop::Phase::configuring_imu;
  bool imu_requirement_met = true;    ///< false: the source needs the IMU and it was never ready
  hal::RtReport rt;                   ///< what the OS granted: memory lock, SCHED_FIFO, affinity
  std::int64_t loop_wall_ns = 0;      ///< from the control thread's first cycle to its last
  std::int64_t loop_cpu_ns = 0;       ///< CPU time of the control thread over that span (with a
                                      ///< simulated head, the plant's step is part of it)
  MemoryReport memory;
};

/// Builds the configured transport (hardware or the in-process simulated head).
std::unique_ptr<loop::Transport> make_transport(const Settings& settings, std::int64_t start_ns);

/// Runs the stabilizer until `stop` is set or the duration ends, then zeroes every velocity
/// reference and leaves the head boards in position mode. Throws std::runtime_error when the
/// CAN interface cannot be opened; the IMU port is (re)opened by a supervisor thread. Throws
/// RealtimeRefused (app/system_check.hpp), before opening anything, when [loop] require_realtime
/// and SCHED_FIFO or mlockall is refused.
RunResult run_daemon(const Settings& settings, const RunOptions& options, std::atomic<bool>& stop);

}  // namespace gazestab::app
