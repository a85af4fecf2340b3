#include "app/timing_report.hpp"

#include <fmt/format.h>

#include <cmath>

#include "app/system_check.hpp"

namespace gazestab::app {
namespace {

std::string percentiles(const loop::LatencyHistogram& h) {
  return fmt::format("min {:.1f}, p50 {:.1f}, p99 {:.1f}, p99.9 {:.1f}, max {:.1f} us", h.min_us(),
                     h.percentile_us(0.5), h.percentile_us(0.99), h.percentile_us(0.999),
                     h.max_us());
}

std::string percentiles_json(const loop::LatencyHistogram& h) {
  return fmt::format(
      R"({{"min": {:.1f}, "mean": {:.1f}, "p50": {:.1f}, "p99": {:.1f}, "p999": {:.1f}, "max": {:.1f}}})",
      h.min_us(), h.mean_us(), h.percentile_us(0.5), h.percentile_us(0.99), h.percentile_us(0.999),
      h.max_us());
}

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string timing_fields(const loop::LoopTiming& t) {
  return fmt::format(R"("wakeup_latency_us": {}, "compute_us": {}, "overruns": {}, "cycles": {})",
                     percentiles_json(t.wakeup), percentiles_json(t.compute), t.overruns, t.cycles);
}

/// Whole microseconds, truncated like cyclictest's (and like the 1-us bins).
long whole_us(double us) { return static_cast<long>(std::floor(us)); }

std::string kib_text(std::size_t bytes) { return fmt::format("{:.1f}", static_cast<double>(bytes) / 1024.0); }

std::string mib(const std::optional<std::uint64_t>& kib) {
  return kib ? fmt::format("{:.1f} MiB", static_cast<double>(*kib) / 1024.0) : "unknown";
}

}  // namespace

std::string describe(const loop::LoopTiming& timing) {
  return fmt::format(
      "cycles {}, overruns (missed periods) {}\nwake-up latency: {}\ncompute time:    {}",
      timing.cycles, timing.overruns, percentiles(timing.wakeup), percentiles(timing.compute));
}

std::string describe(const MemoryReport& memory) {
  std::string faults = "not counted (the run was shorter than 1 s)";
  if (memory.process_faults_after_1s && memory.control_faults_after_1s) {
    faults = fmt::format("minor {} (control thread {}), major {} (control thread {})",
                         memory.process_faults_after_1s->minor, memory.control_faults_after_1s->minor,
                         memory.process_faults_after_1s->major, memory.control_faults_after_1s->major);
  }
  const bool whole_stack = memory.control_stack_used_bytes >= memory.control_stack_prefaulted_bytes;
  return fmt::format("memory: VmRSS {}, VmHWM {}; controller state {} bytes\n"
                     "page faults after the first second: {}\n"
                     "control thread stack: {} KiB used of {} KiB prefaulted{}",
                     mib(memory.resident.rss_kib), mib(memory.resident.hwm_kib), memory.controller_bytes, faults,
                     kib_text(memory.control_stack_used_bytes), kib_text(memory.control_stack_prefaulted_bytes),
                     whole_stack ? " (all of it: it may go deeper, unprefaulted)" : "");
}

std::string timing_json(const loop::LoopTiming& timing) { return fmt::format("{{{}}}", timing_fields(timing)); }

double cpu_share(const RunResult& result) {
  if (result.loop_wall_ns <= 0) return 0.0;
  return static_cast<double>(result.loop_cpu_ns) / static_cast<double>(result.loop_wall_ns);
}

std::string bench_json(const RunResult& result, const BenchContext& context) {
  return fmt::format(
      R"({{{}, "rate_hz": {}, "cpu_share": {:.5f}, "sched_fifo": {}, "mlockall": {}, "pinned": {}, )"
      R"("cpu_latency_held": {}, "kernel_release": {}, "preemption": {}, "command_line": {}}})"
      "\n",
      timing_fields(result.timing), context.rate_hz, cpu_share(result), result.rt.fifo, result.rt.memory_locked,
      result.rt.pinned, result.rt.cpu_latency_held, json_string(context.kernel.release), json_string(preemption_model(context.kernel)),
      json_string(context.command_line));
}

std::string cyclictest_histogram(const loop::LoopTiming& timing) {
  const auto& wake = timing.wakeup;
  const auto& compute = timing.compute;
  std::string out = "# gazestab bench-loop: column 1 wake-up latency, column 2 compute time (us)\n# Histogram\n";
  out.reserve(out.size() + wake.bins().size() * 21 + 256);
  for (std::size_t i = 0; i < wake.bins().size(); ++i) {
    fmt::format_to(std::back_inserter(out), "{:06d} {:06d} {:06d}\n", i, wake.bins()[i], compute.bins()[i]);
  }
  const auto in_bins = [](const loop::LatencyHistogram& h) { return h.count() - h.overflow(); };
  fmt::format_to(std::back_inserter(out),
                 "# Total: {:09d} {:09d}\n# Min Latencies: {:05d} {:05d}\n# Avg Latencies: {:05d} {:05d}\n"
                 "# Max Latencies: {:05d} {:05d}\n# Histogram Overflows: {:05d} {:05d}\n",
                 in_bins(wake), in_bins(compute), whole_us(wake.min_us()), whole_us(compute.min_us()),
                 whole_us(wake.mean_us()), whole_us(compute.mean_us()), whole_us(wake.max_us()),
                 whole_us(compute.max_us()), wake.overflow(), compute.overflow());
  return out;
}

}  // namespace gazestab::app
