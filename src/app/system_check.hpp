// `gazestab check-system`: what an engineer deploying wants to know before starting, judged from
// the OS's readings (hal/os/system_probe.hpp, hal/can/can_link.hpp) against the settings: one
// plain line per check, each a must (the daemon cannot run as configured without it) or a should.
// And the refusal of `[loop] require_realtime`.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/settings.hpp"
#include "can/can_link.hpp"
#include "os/system_probe.hpp"

namespace gazestab::app {

/// The exit status of check-system with a must missing, and of run and bench-loop refused by
/// [loop] require_realtime (main.cpp).
inline constexpr int kExitSystemRefused = 5;

enum class Need { must, should, info };

struct CheckLine {
  Need need = Need::info;
  bool ok = true;
  std::string text;
};

struct SystemReadings {
  hal::RtProbe rt;
  hal::KernelInfo kernel;
  hal::CpuInfo cpus;
  std::optional<hal::CanLinkInfo> can;          ///< the hardware transport's only
  std::optional<hal::SerialDeviceInfo> serial;  ///< the hardware transport's only
  int cpu_latency_error = 0;  ///< errno of /dev/cpu_dma_latency for writing; 0 = writable
};

/// Reads what the checks need (tries SCHED_FIFO and mlockall as `settings` configure them).
SystemReadings read_system(const Settings& settings);

std::vector<CheckLine> check_system(const Settings& settings, const SystemReadings& readings);

/// "ok       SCHED_FIFO ...", "MISSING  ...", "warning  ...", "info     ...", one line each.
std::string render(const std::vector<CheckLine>& lines);

/// True when no must is missing.
bool musts_met(const std::vector<CheckLine>& lines);

/// Why the daemon must not start under [loop] require_realtime: SCHED_FIFO or mlockall refused
/// (and why), or nothing.
std::optional<std::string> realtime_refusal(const hal::RtSettings& rt, const hal::RtProbe& probe);

/// "PREEMPT_RT", "PREEMPT_DYNAMIC", "PREEMPT" or "no forced preemption" (from /sys/kernel/realtime
/// and uname -v).
std::string preemption_model(const hal::KernelInfo& kernel);

/// `cpu` in a sysfs CPU list ("0-3,6,8-9").
bool cpu_listed(const std::string& list, int cpu);

/// run / bench-loop refused by [loop] require_realtime.
struct RealtimeRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace gazestab::app
