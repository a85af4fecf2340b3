// The daemon's word to the service manager (systemd Type=notify, WatchdogSec=): READY=1 once the
// control loop cycles, WATCHDOG=1 every half watchdog interval while the loop's cycle counter
// advances (a stuck loop stops them and systemd restarts the service), STOPPING=1 when the loop
// ends. An ordinary thread reads the counter the control thread stores (one relaxed atomic store
// per cycle: nothing else of this reaches the control thread). Nothing at all without
// $NOTIFY_SOCKET.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>

#include "os/service_manager.hpp"
#include "os/thread.hpp"

namespace gazestab::app {

/// What to send at one look at the counter.
struct NotifyDecision {
  bool ready = false;
  bool watchdog = false;
};

/// When to say READY=1 and WATCHDOG=1, from the cycle counter and the time alone.
class NotifySchedule {
 public:
  /// `watchdog_us`: $WATCHDOG_USEC (none: no watchdog).
  explicit NotifySchedule(std::optional<std::int64_t> watchdog_us);
  /// READY the first time `cycles` differs from its start value; WATCHDOG when half the watchdog
  /// interval passed since the last one (or READY) and `cycles` moved since then.
  NotifyDecision step(std::uint32_t cycles, std::int64_t now_ns);
  /// How often step() is to be called: a tenth of the watchdog interval, at most 50 ms.
  std::int64_t look_period_ns() const noexcept { return look_period_ns_; }

 private:
  std::int64_t half_interval_ns_;  ///< 0: no watchdog
  std::int64_t look_period_ns_;
  bool ready_ = false;
  std::uint32_t cycles_at_ping_ = 0;
  std::int64_t ping_ns_ = 0;
};

class ServiceNotifier {
 public:
  /// Starts the thread when `socket` is enabled.
  ServiceNotifier(hal::NotifySocket socket, std::optional<std::int64_t> watchdog_us,
                  const std::atomic<std::uint32_t>& cycles);
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;
  /// stopping() if not yet.
  ~ServiceNotifier();

  /// Ends the thread and sends STOPPING=1.
  void stopping();
  /// Datagrams the socket refused (the first one is said once, as a warning).
  std::uint64_t send_failures() const noexcept { return send_failures_.load(); }

 private:
  /// Its thread's stack (not RLIMIT_STACK's 8 MiB, all resident under mlockall): each of the
  /// daemon's ordinary threads touched about 13 KiB, the control socket's serving commands.
  static constexpr std::size_t kStackBytes = 64u << 10;
  void run();
  void send(const char* state);

  hal::NotifySocket socket_;
  NotifySchedule schedule_;
  const std::atomic<std::uint32_t>& cycles_;
  std::atomic<std::uint64_t> send_failures_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  hal::Thread thread_;
};

}  // namespace gazestab::app
