// Monotonic time and absolute-deadline sleep: the only clock the loop uses.
#pragma once

#include <cstdint>

namespace gazestab::hal {

/// CLOCK_MONOTONIC in ns. Real-time safe (vDSO, no syscall on x86-64/aarch64).
std::int64_t monotonic_ns() noexcept;

/// CLOCK_REALTIME in ns: wall-clock time, only to anchor logs (it jumps; the loop never uses it).
std::int64_t realtime_ns() noexcept;

/// CPU time the calling thread has used, in ns (CLOCK_THREAD_CPUTIME_ID).
std::int64_t thread_cpu_ns() noexcept;

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (clock_nanosleep TIMER_ABSTIME, resumed on
/// EINTR). Unlike std::this_thread::sleep_until, a preemption before the call cannot lengthen
/// the period. Real-time safe.
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

inline constexpr std::int64_t kNsPerSec = 1'000'000'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerUs = 1'000;

}  // namespace gazestab::hal
