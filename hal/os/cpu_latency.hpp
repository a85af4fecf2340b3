// The PM QoS CPU latency request (Documentation/power/pm_qos_interface.rst): while
// /dev/cpu_dma_latency is held open with a value written, the cpuidle governor keeps every CPU
// out of idle states slower to leave than that many microseconds. A deep C-state's exit is
// wake-up latency the loop pays every period; cyclictest holds 0 for its whole run, so does the
// daemon (`[loop] max_cpu_latency_us`). Start-up only.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace gazestab::hal {

inline constexpr std::string_view kCpuLatencyDevice = "/dev/cpu_dma_latency";

/// 0 if `device` can be opened for writing, its errno otherwise (check-system).
int cpu_latency_access_error(std::string_view device = kCpuLatencyDevice);

class CpuLatencyRequest {
 public:
  CpuLatencyRequest() = default;
  ~CpuLatencyRequest();
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;

  /// Opens `device` and writes max_us (a binary s32, as the kernel reads it); the request lasts
  /// until this object is destroyed. False, with the reason and the errno text in error().
  bool hold(std::int32_t max_us, std::string_view device = kCpuLatencyDevice);
  bool held() const noexcept { return fd_ >= 0; }
  const std::string& error() const noexcept { return error_; }

 private:
  int fd_ = -1;
  std::string error_;
};

}  // namespace gazestab::hal
