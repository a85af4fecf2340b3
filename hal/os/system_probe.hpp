// What `gazestab check-system` and `[loop] require_realtime` read from the OS: what the real-time
// setup may do (tried, and the limits behind it), the kernel, the CPUs, a serial port. Reads
// only; the judging is src/app/system_check.hpp. File reads below `root` ("/" on a real system; a
// fake tree in tests).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "os/rt_thread.hpp"

namespace gazestab::hal {

/// SCHED_FIFO and mlockall tried, and what decides them.
struct RtProbe {
  int fifo_error = -1;   ///< errno of a thread created at SCHED_FIFO `priority`; 0 = granted; -1 = not tried
  int mlock_error = -1;  ///< errno of mlockall(MCL_CURRENT | MCL_FUTURE); 0 = granted; -1 = not tried
  std::optional<std::uint64_t> rlimit_rtprio;   ///< soft RLIMIT_RTPRIO; empty = unlimited
  std::optional<std::uint64_t> rlimit_memlock;  ///< soft RLIMIT_MEMLOCK, bytes; empty = unlimited
  bool cap_sys_nice = false;  ///< in the effective set (/proc/self/status CapEff)
  bool cap_ipc_lock = false;
  std::optional<long> sched_rt_runtime_us;   ///< /proc/sys/kernel/sched_rt_runtime_us (-1 = no throttling)
  std::optional<long> cgroup_rt_runtime_us;  ///< cpu.rt_runtime_us of this process's cgroup (CONFIG_RT_GROUP_SCHED)
};

/// Tries what `settings` asks for (SCHED_FIFO at settings.priority when > 0, on a short thread
/// without affinity; mlockall when settings.lock_memory) and reads the limits. Leaves the memory
/// locked when it was granted.
RtProbe probe_realtime(const RtSettings& settings, const std::filesystem::path& root = "/");

struct KernelInfo {
  std::string release;              ///< uname -r
  std::string version;              ///< uname -v ("#1 SMP PREEMPT_RT ...")
  std::optional<bool> realtime;     ///< /sys/kernel/realtime = 1 (PREEMPT_RT kernels have it)
};
KernelInfo read_kernel(const std::filesystem::path& root = "/");

struct CpuInfo {
  std::string online;    ///< /sys/devices/system/cpu/online, a CPU list ("0-3")
  std::string isolated;  ///< /sys/devices/system/cpu/isolated ("" = none)
};
CpuInfo read_cpus(const std::filesystem::path& root = "/");

struct SerialDeviceInfo {
  bool exists = false;
  int access_error = 0;            ///< errno of access(R_OK | W_OK); 0 = read-write permitted
  std::string tty;                 ///< the device's name after symlinks ("ttyUSB0")
  std::optional<int> latency_timer_ms;  ///< /sys/bus/usb-serial/devices/TTY/latency_timer (FTDI)
};
/// `port` is a device path (/dev/ttyUSB0, /dev/serial/by-id/...), not below `root`.
SerialDeviceInfo read_serial_device(const std::string& port, const std::filesystem::path& root = "/");

}  // namespace gazestab::hal
