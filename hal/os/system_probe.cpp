#include "os/system_probe.hpp"

#include <pthread.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>

namespace gazestab::hal {
namespace {

constexpr int kCapSysNice = 23;  // linux/capability.h
constexpr int kCapIpcLock = 14;

std::optional<std::string> read_line(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) return std::nullopt;
  return line;
}

std::optional<long> read_long(const std::filesystem::path& file) {
  const auto line = read_line(file);
  if (!line) return std::nullopt;
  try {
    return std::stol(*line);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::optional<std::uint64_t> soft_limit(int resource) {
  rlimit limit{};
  if (getrlimit(resource, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return std::nullopt;
  return static_cast<std::uint64_t>(limit.rlim_cur);
}

/// The effective capability mask (CapEff: in /proc/self/status).
std::uint64_t effective_capabilities(const std::filesystem::path& root) {
  std::ifstream in(root / "proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("CapEff:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
  }
  return 0;
}

/// cpu.rt_runtime_us of this process's cgroup (cgroup v1's cpu controller; v2 has none).
std::optional<long> cgroup_rt_runtime(const std::filesystem::path& root) {
  std::ifstream in(root / "proc/self/cgroup");
  for (std::string line; std::getline(in, line);) {
    // "4:cpu,cpuacct:/system.slice/gazestab.service" or "0::/user.slice/..."
    const auto slash = line.find(":/");
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash + 2);
    for (const char* mount : {"sys/fs/cgroup/cpu,cpuacct", "sys/fs/cgroup/cpu", "sys/fs/cgroup"}) {
      if (auto v = read_long(root / mount / path / "cpu.rt_runtime_us")) return v;
    }
  }
  return std::nullopt;
}

void* idle_thread(void* /*arg*/) { return nullptr; }

int try_fifo_thread(int priority) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  sched_param param{};
  param.sched_priority = priority;
  pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
  pthread_attr_setschedparam(&attr, &param);
  pthread_t thread{};
  const int error = pthread_create(&thread, &attr, &idle_thread, nullptr);
  if (error == 0) pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  return error;
}

}  // namespace

RtProbe probe_realtime(const RtSettings& settings, const std::filesystem::path& root) {
  RtProbe p;
  if (settings.priority > 0) p.fifo_error = try_fifo_thread(settings.priority);
  if (settings.lock_memory) p.mlock_error = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno;
  p.rlimit_rtprio = soft_limit(RLIMIT_RTPRIO);
  p.rlimit_memlock = soft_limit(RLIMIT_MEMLOCK);
  const std::uint64_t caps = effective_capabilities(root);
  p.cap_sys_nice = (caps >> kCapSysNice) & 1U;
  p.cap_ipc_lock = (caps >> kCapIpcLock) & 1U;
  p.sched_rt_runtime_us = read_long(root / "proc/sys/kernel/sched_rt_runtime_us");
  p.cgroup_rt_runtime_us = cgroup_rt_runtime(root);
  return p;
}

KernelInfo read_kernel(const std::filesystem::path& root) {
  KernelInfo k;
  utsname names{};
  if (uname(&names) == 0) {
    k.release = names.release;
    k.version = names.version;
  }
  if (const auto flag = read_long(root / "sys/kernel/realtime")) k.realtime = *flag == 1;
  return k;
}

CpuInfo read_cpus(const std::filesystem::path& root) {
  const std::filesystem::path dir = root / "sys/devices/system/cpu";
  return CpuInfo{read_line(dir / "online").value_or(""), read_line(dir / "isolated").value_or("")};
}

SerialDeviceInfo read_serial_device(const std::string& port, const std::filesystem::path& root) {
  SerialDeviceInfo s;
  std::error_code ec;
  const auto device = std::filesystem::canonical(port, ec);
  s.exists = !ec;
  if (!s.exists) return s;
  s.access_error = ::access(device.c_str(), R_OK | W_OK) == 0 ? 0 : errno;
  s.tty = device.filename().string();
  if (const auto timer = read_long(root / "sys/bus/usb-serial/devices" / s.tty / "latency_timer")) {
    s.latency_timer_ms = static_cast<int>(*timer);
  }
  return s;
}

}  // namespace gazestab::hal
