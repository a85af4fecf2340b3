#include "app/service_notifier.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/message.hpp"
#include "os/clock.hpp"

namespace gazestab::app {

static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "the control thread's counter store must not lock");

NotifySchedule::NotifySchedule(std::optional<std::int64_t> watchdog_us)
    : half_interval_ns_(watchdog_us ? *watchdog_us * hal::kNsPerUs / 2 : 0),
      look_period_ns_(std::min<std::int64_t>(50 * hal::kNsPerMs,
                                             watchdog_us ? *watchdog_us * hal::kNsPerUs / 10 : INT64_MAX)) {}

NotifyDecision NotifySchedule::step(std::uint32_t cycles, std::int64_t now_ns) {
  NotifyDecision d;
  if (!ready_) {
    if (cycles == cycles_at_ping_) return d;
    ready_ = d.ready = true;
  } else if (half_interval_ns_ > 0 && now_ns - ping_ns_ >= half_interval_ns_ && cycles != cycles_at_ping_) {
    d.watchdog = true;
  } else {
    return d;
  }
  cycles_at_ping_ = cycles;
  ping_ns_ = now_ns;
  return d;
}

ServiceNotifier::ServiceNotifier(hal::NotifySocket socket, std::optional<std::int64_t> watchdog_us,
                                 const std::atomic<std::uint32_t>& cycles)
    : socket_(std::move(socket)), schedule_(watchdog_us), cycles_(cycles) {
  if (socket_.enabled()) thread_ = hal::Thread(kStackBytes, [this] { run(); });
}

ServiceNotifier::~ServiceNotifier() { stopping(); }

void ServiceNotifier::stopping() {
  if (!thread_.joinable()) return;
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
  send("STOPPING=1");
}

void ServiceNotifier::run() {
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, std::chrono::nanoseconds(schedule_.look_period_ns()), [this] { return stop_; })) {
    const NotifyDecision d = schedule_.step(cycles_.load(std::memory_order_relaxed), hal::monotonic_ns());
    if (d.ready) send("READY=1");
    if (d.watchdog) send("WATCHDOG=1");
  }
}

void ServiceNotifier::send(const char* state) {
  if (socket_.send(state)) return;
  if (send_failures_.fetch_add(1) == 0) {
    say_to_stderr(Priority::warning, "gazestab: warning: the service manager's socket ($NOTIFY_SOCKET) refused {}: {}",
                  state, std::strerror(errno));
  }
}

}  // namespace gazestab::app
