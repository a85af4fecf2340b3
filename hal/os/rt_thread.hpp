// Real-time process and thread setup (see ../shared/reference/realtime-linux.md §2.4). Start-up only.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace gazestab::hal {

/// Settings keys, ranges and defaults of priority, cpu, lock_memory, require_realtime: settings
/// schema, [loop].
struct RtSettings {
  int priority = 80;         ///< SCHED_FIFO priority; 0 = SCHED_OTHER
  int cpu = -1;              ///< CPU the control thread is pinned to; -1 = any
  bool lock_memory = true;   ///< mlockall, malloc trim/mmap off, heap and stack prefault
  bool require_realtime = true;  ///< refuse to start when SCHED_FIFO or mlockall is refused
  int max_cpu_latency_us = 0;  ///< PM QoS CPU latency held while running (os/cpu_latency.hpp); -1 = none
  /// Heap touched (allocated and freed) after the loop's state is built, for what the other
  /// threads allocate later (the control socket's clients and replies, a timing log started by
  /// `gazestab ctl`): those allocations reuse resident pages and take no page fault.
  std::size_t prefault_heap_bytes = 128u << 10;
  /// The control thread's stack, touched before its first cycle (the simulated head's loop,
  /// plant included, goes 5.2 KiB deep: 12x that); its stack is this plus kStackSlackBytes.
  /// RtReport::stack_used_bytes says what a run used of it.
  std::size_t prefault_stack_bytes = 64u << 10;
};

/// Above the prefaulted part of the control thread's stack: the thread's entry frame, its TLS.
inline constexpr std::size_t kStackSlackBytes = 16u << 10;

/// What the OS granted; every refusal is one line in `warnings` and the loop runs on.
struct RtReport {
  bool memory_locked = false;
  bool fifo = false;
  bool pinned = false;
  bool cpu_latency_held = false;  ///< the max_cpu_latency_us request is held
  std::vector<std::string> warnings;
  /// The deepest the control thread's stack went, bytes (up to prefault_stack_bytes: all of it
  /// means at least that much).
  std::size_t stack_used_bytes = 0;
};

/// mallopt(M_ARENA_MAX, 1): every thread allocates from the main heap, which the heap prefault
/// made resident, and not from an arena of its own (a fresh mapping per thread that grows, and
/// under mlockall is locked, as the thread allocates). Call before any other thread starts.
void use_one_malloc_arena() noexcept;

/// mlockall(MCL_CURRENT|MCL_FUTURE), mallopt(M_TRIM_THRESHOLD, -1), mallopt(M_MMAP_MAX, 0), then
/// touches `prefault_heap_bytes` of heap so later allocations reuse resident pages.
void lock_process_memory(const RtSettings& settings, RtReport& report);

/// Runs `body` on a new thread created with explicit SCHED_FIFO priority and CPU affinity
/// (PTHREAD_EXPLICIT_SCHED: without it the attributes are ignored), its stack prefaulted, and
/// joins it; `report.stack_used_bytes` is then how deep its stack went. Falls back to an
/// ordinary thread, with a warning, where the OS refuses RT.
void run_rt_thread(const RtSettings& settings, RtReport& report, const std::function<void()>& body);

}  // namespace gazestab::hal
