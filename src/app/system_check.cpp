#include "app/system_check.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <sstream>

#include "os/cpu_latency.hpp"

namespace gazestab::app {
namespace {

constexpr std::uint32_t kHeadBitrate = 1'000'000;
constexpr const char* kFtdiRule = "the udev rule 60-gazestab-ftdi-latency.rules of the package (/usr/lib/udev/rules.d; tools/deploy/)";

CheckLine must(bool ok, std::string text) { return {Need::must, ok, std::move(text)}; }
CheckLine should(bool ok, std::string text) { return {Need::should, ok, std::move(text)}; }
CheckLine info(std::string text) { return {Need::info, true, std::move(text)}; }

std::string limit_text(const std::optional<std::uint64_t>& limit) {
  return limit ? std::to_string(*limit) : std::string("unlimited");
}

/// Why SCHED_FIFO at `priority` is (or would be) refused, from the limits behind it.
std::string fifo_reason(int priority, const hal::RtProbe& p) {
  if (p.sched_rt_runtime_us && *p.sched_rt_runtime_us == 0) {
    return "kernel.sched_rt_runtime_us is 0: no real-time runtime at all";
  }
  if (p.cgroup_rt_runtime_us && *p.cgroup_rt_runtime_us == 0) {
    return "CONFIG_RT_GROUP_SCHED with no runtime budget for this cgroup (cpu.rt_runtime_us 0): boot "
           "with rt_group_sched=0 or give the slice a budget";
  }
  if (!p.cap_sys_nice && p.rlimit_rtprio && *p.rlimit_rtprio < static_cast<std::uint64_t>(priority)) {
    return fmt::format("RLIMIT_RTPRIO is {} and no CAP_SYS_NICE: LimitRTPRIO={} in the unit, or rtprio "
                       "{} in /etc/security/limits.conf",
                       *p.rlimit_rtprio, priority, priority);
  }
  return std::strerror(p.fifo_error);
}

std::string memlock_reason(const hal::RtProbe& p) {
  return fmt::format("RLIMIT_MEMLOCK is {} bytes and no CAP_IPC_LOCK: LimitMEMLOCK=infinity in the "
                     "unit, or memlock unlimited in /etc/security/limits.conf",
                     limit_text(p.rlimit_memlock));
}

CheckLine fifo_line(const hal::RtSettings& rt, const hal::RtProbe& p) {
  if (rt.priority == 0) return info("SCHED_FIFO: not asked for ([loop] priority = 0): an ordinary thread");
  if (p.fifo_error == 0) return must(true, fmt::format("SCHED_FIFO priority {}: permitted", rt.priority));
  return must(false, fmt::format("SCHED_FIFO priority {}: refused ({}): {}", rt.priority,
                                 std::strerror(p.fifo_error), fifo_reason(rt.priority, p)));
}

/// mlockall must be granted and stay possible as the daemon grows (MCL_FUTURE): an unlimited
/// RLIMIT_MEMLOCK or CAP_IPC_LOCK.
CheckLine mlock_line(const hal::RtSettings& rt, const hal::RtProbe& p) {
  if (!rt.lock_memory) return info("mlockall: not asked for ([loop] lock_memory = false)");
  if (p.mlock_error != 0) {
    return must(false, fmt::format("mlockall: refused ({}): {}", std::strerror(p.mlock_error), memlock_reason(p)));
  }
  if (p.rlimit_memlock && !p.cap_ipc_lock) {
    return must(false, fmt::format("mlockall: permitted now, but {}; the daemon's locked memory would run "
                                   "out", memlock_reason(p)));
  }
  return must(true, "mlockall: permitted");
}

CheckLine cpu_latency_line(const hal::RtSettings& rt, int error) {
  if (rt.max_cpu_latency_us < 0) return info("CPU latency request: not asked for ([loop] max_cpu_latency_us = -1)");
  if (error == 0) {
    return should(true, fmt::format("CPU latency request {} us: {} writable", rt.max_cpu_latency_us, hal::kCpuLatencyDevice));
  }
  return should(false, fmt::format("CPU latency request: {} not writable ({}): idle states' exit latency adds to "
                                   "every wake-up; the package's udev rule gives the group gazestab write access",
                                   hal::kCpuLatencyDevice, std::strerror(error)));
}

/// Debian's real-time kernel package for the architecture this was built for.
constexpr const char* kRtKernelPackage =
#if defined(__aarch64__)
    "linux-image-rt-arm64";
#elif defined(__arm__)
    "linux-image-rt-armmp";
#else
    "linux-image-rt-amd64";
#endif

CheckLine kernel_line(const hal::KernelInfo& k) {
  const std::string model = preemption_model(k);
  if (model == "PREEMPT_RT") return should(true, fmt::format("kernel {}: PREEMPT_RT", k.release));
  return should(false, fmt::format("kernel {}: not PREEMPT_RT ({}): wake-up latencies of milliseconds "
                                   "are possible ({})",
                                   k.release, model, kRtKernelPackage));
}

void add_cpu_lines(int cpu, const hal::CpuInfo& c, std::vector<CheckLine>& out) {
  if (cpu < 0) {
    out.push_back(info("CPU: not pinned ([loop] cpu = -1)"));
    return;
  }
  if (!cpu_listed(c.online, cpu)) {
    out.push_back(must(false, fmt::format("CPU {}: not online (online: {})", cpu, c.online)));
    return;
  }
  out.push_back(must(true, fmt::format("CPU {}: online", cpu)));
  out.push_back(cpu_listed(c.isolated, cpu)
                    ? should(true, fmt::format("CPU {}: isolated", cpu))
                    : should(false, fmt::format("CPU {}: not isolated (isolated: {}): isolcpus={} nohz_full={} "
                                                "rcu_nocbs={} on the kernel command line",
                                                cpu, c.isolated.empty() ? "none" : c.isolated, cpu, cpu, cpu)));
}

void add_can_lines(const std::string& iface, const hal::CanLinkInfo& can, std::vector<CheckLine>& out) {
  if (!can.exists || !can.is_can) {
    out.push_back(must(false, fmt::format("CAN {}: {}", iface, can.exists ? "not a CAN interface" : "no such interface")));
    return;
  }
  out.push_back(must(can.up, fmt::format("CAN {}: {} (operstate {}){}", iface, can.up ? "up" : "down",
                                         can.operstate, can.up ? "" : ": ip link set " + iface + " up")));
  if (can.kind == "vcan") {
    out.push_back(info(fmt::format("CAN {}: virtual (vcan): no bitrate, no controller state", iface)));
    return;
  }
  if (!can.bitrate) {
    out.push_back(must(false, fmt::format("CAN {}: bitrate unknown: ip link set {} type can bitrate {}", iface, iface, kHeadBitrate)));
  } else {
    out.push_back(must(*can.bitrate == kHeadBitrate,
                       fmt::format("CAN {}: bitrate {}{}", iface, *can.bitrate,
                                   *can.bitrate == kHeadBitrate ? "" : fmt::format(" (the head's bus runs at {})", kHeadBitrate))));
  }
  if (can.state) {
    const auto s = *can.state;
    const bool usable = s != hal::CanControllerState::bus_off && s != hal::CanControllerState::stopped;
    const CheckLine line{usable ? Need::should : Need::must, s == hal::CanControllerState::error_active,
                         fmt::format("CAN {}: state {}", iface, hal::to_string(s))};
    out.push_back(line);
  }
}

void add_serial_lines(const std::string& port, const hal::SerialDeviceInfo& s, std::vector<CheckLine>& out) {
  if (!s.exists) {
    out.push_back(must(false, fmt::format("serial {}: no such device", port)));
    return;
  }
  out.push_back(must(s.access_error == 0,
                     s.access_error == 0
                         ? fmt::format("serial {}: read-write", port)
                         : fmt::format("serial {}: no read-write permission ({}): add the service user to "
                                       "group dialout",
                                       port, std::strerror(s.access_error))));
  if (!s.latency_timer_ms) {
    out.push_back(info(fmt::format("serial {}: {} is not a USB serial converter (no latency timer)", port, s.tty)));
    return;
  }
  const bool fast = *s.latency_timer_ms <= 1;
  out.push_back(should(fast, fast ? fmt::format("serial {}: USB latency timer {} ms", port, *s.latency_timer_ms)
                                  : fmt::format("serial {}: USB latency timer {} ms delays every gyro sample: "
                                                "install {}, or echo 1 > /sys/bus/usb-serial/devices/{}/latency_timer",
                                                port, *s.latency_timer_ms, kFtdiRule, s.tty)));
}

}  // namespace

std::string preemption_model(const hal::KernelInfo& k) {
  if (k.realtime.value_or(false) || k.version.find("PREEMPT_RT") != std::string::npos) return "PREEMPT_RT";
  if (k.version.find("PREEMPT_DYNAMIC") != std::string::npos) return "PREEMPT_DYNAMIC";
  if (k.version.find("PREEMPT") != std::string::npos) return "PREEMPT";
  return "no forced preemption";
}

SystemReadings read_system(const Settings& settings) {
  SystemReadings r;
  r.rt = hal::probe_realtime(settings.rt);
  r.kernel = hal::read_kernel();
  r.cpus = hal::read_cpus();
  r.cpu_latency_error = hal::cpu_latency_access_error();
  if (settings.transport == TransportKind::hardware) {
    r.can = hal::read_can_link(settings.can_iface);
    r.serial = hal::read_serial_device(settings.imu_port.port);
  }
  return r;
}

std::vector<CheckLine> check_system(const Settings& settings, const SystemReadings& r) {
  std::vector<CheckLine> out;
  out.push_back(fifo_line(settings.rt, r.rt));
  out.push_back(mlock_line(settings.rt, r.rt));
  out.push_back(kernel_line(r.kernel));
  out.push_back(cpu_latency_line(settings.rt, r.cpu_latency_error));
  add_cpu_lines(settings.rt.cpu, r.cpus, out);
  if (r.can) add_can_lines(settings.can_iface, *r.can, out);
  if (r.serial) add_serial_lines(settings.imu_port.port, *r.serial, out);
  if (settings.transport == TransportKind::sim) out.push_back(info("CAN and serial port: not used (transport = sim)"));
  return out;
}

std::string render(const std::vector<CheckLine>& lines) {
  std::string out;
  for (const auto& l : lines) {
    const char* word = l.need == Need::info ? "info" : l.ok ? "ok" : l.need == Need::must ? "MISSING" : "warning";
    out += fmt::format("{:<8} {}\n", word, l.text);
  }
  return out;
}

bool musts_met(const std::vector<CheckLine>& lines) {
  for (const auto& l : lines) {
    if (l.need == Need::must && !l.ok) return false;
  }
  return true;
}

std::optional<std::string> realtime_refusal(const hal::RtSettings& rt, const hal::RtProbe& p) {
  if (rt.priority > 0 && p.fifo_error != 0) {
    return fmt::format("SCHED_FIFO priority {} refused ({}): {}", rt.priority, std::strerror(p.fifo_error),
                       fifo_reason(rt.priority, p));
  }
  if (rt.lock_memory && p.mlock_error != 0) {
    return fmt::format("mlockall refused ({}): {}", std::strerror(p.mlock_error), memlock_reason(p));
  }
  return std::nullopt;
}

bool cpu_listed(const std::string& list, int cpu) {
  std::istringstream in(list);
  for (std::string range; std::getline(in, range, ',');) {
    const auto dash = range.find('-');
    try {
      const int first = std::stoi(range.substr(0, dash));
      const int last = dash == std::string::npos ? first : std::stoi(range.substr(dash + 1));
      if (cpu >= first && cpu <= last) return true;
    } catch (const std::exception&) {
      return false;
    }
  }
  return false;
}

}  // namespace gazestab::app
