// The fixed-rate schedule: deadlines start + i * period on CLOCK_MONOTONIC (no drift), wake-up
// latency and compute time of every cycle into 1-us histograms, missed periods counted.
#pragma once

#include <atomic>
#include <cstdint>

#include "loop/histogram.hpp"
#include "os/clock.hpp"

namespace gazestab::loop {

struct LoopTiming {
  LatencyHistogram wakeup;   ///< now - deadline at wake-up
  LatencyHistogram compute;  ///< time spent in the cycle body
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;  ///< periods whose deadline passed before the previous cycle ended
};

/// What one cycle learns of its schedule.
struct CycleClock {
  std::uint64_t index = 0;      ///< period number since start (skips over missed periods)
  std::int64_t deadline_ns = 0;
  std::int64_t wake_ns = 0;
};

/// Runs `body(const CycleClock&)` once per period until `stop` is set or `max_cycles` ran
/// (0 = no limit). A cycle that ends after the next deadline counts every period it missed and
/// the schedule resumes at the next future deadline: cycles are never run in a burst to catch up.
/// Real-time safe when body is.
template <typename Body>
void run_fixed_rate(std::int64_t period_ns, const std::atomic<bool>& stop,
                    std::uint64_t max_cycles, LoopTiming& timing, Body&& body) {
  const std::int64_t start_ns = hal::monotonic_ns() + period_ns;
  CycleClock clock;
  while (!stop.load(std::memory_order_relaxed) &&
         (max_cycles == 0 || clock.index < max_cycles)) {  // periods, missed ones included
    clock.deadline_ns = start_ns + static_cast<std::int64_t>(clock.index) * period_ns;
    hal::sleep_until_ns(clock.deadline_ns);
    clock.wake_ns = hal::monotonic_ns();
    timing.wakeup.record_ns(clock.wake_ns - clock.deadline_ns);
    body(static_cast<const CycleClock&>(clock));
    const std::int64_t end_ns = hal::monotonic_ns();
    timing.compute.record_ns(end_ns - clock.wake_ns);
    ++timing.cycles;
    const auto next = static_cast<std::uint64_t>((end_ns - start_ns) / period_ns) + 1;
    const std::uint64_t wanted = clock.index + 1;
    if (next > wanted) timing.overruns += next - wanted;
    clock.index = next > wanted ? next : wanted;
  }
}

}  // namespace gazestab::loop
