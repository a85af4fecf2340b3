// The process's memory as the OS counts it: resident set (/proc/self/status) and page faults
// (getrusage), for the daemon's exit summary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>

namespace gazestab::hal {

struct ResidentSet {
  std::optional<std::uint64_t> rss_kib;  ///< VmRSS: resident now, KiB
  std::optional<std::uint64_t> hwm_kib;  ///< VmHWM: the peak resident set, KiB
};
/// VmRSS and VmHWM of this process (`root` "/" on a real system; a fake tree in tests).
ResidentSet read_resident_set(const std::filesystem::path& root = "/");
/// The value of `key` ("VmRSS") in /proc/PID/status text, KiB; empty when missing.
std::optional<std::uint64_t> status_kib(std::string_view status, std::string_view key);

struct PageFaults {
  std::uint64_t minor = 0;  ///< served without I/O (first touch of a page, copy-on-write)
  std::uint64_t major = 0;  ///< needed I/O
};
/// The whole process's page faults so far (getrusage RUSAGE_SELF).
PageFaults process_page_faults() noexcept;
/// The calling thread's page faults so far (getrusage RUSAGE_THREAD). One system call.
PageFaults thread_page_faults() noexcept;

}  // namespace gazestab::hal
