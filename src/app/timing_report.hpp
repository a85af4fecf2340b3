// What leaves the process of the loop's timing: the exit summary's words, bench-loop's JSON, and
// the histograms in cyclictest's -h text format (so the tools people use on cyclictest read ours).
#pragma once

#include <string>

#include "app/daemon.hpp"
#include "os/system_probe.hpp"

namespace gazestab::app {

/// "cycles 300, overruns (missed periods) 0\nwake-up latency: min .. max us\ncompute time: ..."
std::string describe(const loop::LoopTiming& timing);

/// "memory: VmRSS .. MiB, VmHWM .. MiB; controller state .. bytes" and the page faults after the
/// first second, two lines.
std::string describe(const MemoryReport& memory);

/// {"wakeup_latency_us": {min, mean, p50, p99, p999, max}, "compute_us": {...}, "overruns",
/// "cycles"}, one line without a newline (the control socket's status carries it).
std::string timing_json(const loop::LoopTiming& timing);

/// The control thread's CPU time over the wall time of its loop (0 without cycles).
double cpu_share(const RunResult& result);

/// Where a bench-loop ran: what its JSON says besides the timing.
struct BenchContext {
  std::string command_line;
  double rate_hz = 0.0;
  hal::KernelInfo kernel;
};

/// timing_json's keys, "rate_hz", "cpu_share" (control thread CPU time / wall time), "sched_fifo",
///  "mlockall", "pinned", "kernel_release", "preemption", "command_line"}, one line.
std::string bench_json(const RunResult& result, const BenchContext& context);

/// cyclictest -h format, one column per histogram as cyclictest prints one per thread: column 1
/// the wake-up latency, column 2 the compute time; "%06d %06lu %06lu" per 1-us bin, then
/// "# Total", "# Min Latencies", "# Avg Latencies", "# Max Latencies", "# Histogram Overflows".
std::string cyclictest_histogram(const loop::LoopTiming& timing);

}  // namespace gazestab::app
