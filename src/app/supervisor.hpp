// An ordinary thread that services a transport (loop::Transport::service(): re-opens a closed or
// lost IMU port) every `period` until destroyed. Never the control thread.
#pragma once

#include <atomic>
#include <chrono>
#include <thread>

#include "os/thread.hpp"

#include "loop/transport.hpp"

namespace gazestab::app {

class Supervisor {
 public:
  Supervisor(loop::Transport& transport, std::chrono::milliseconds period)
      : thread_(kStackBytes, [this, &transport, period] {
          while (!stop_.load()) {
            transport.service();
            std::this_thread::sleep_for(period);
          }
        }) {}
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;
  ~Supervisor() {
    stop_.store(true);
    thread_.join();
  }

 private:
  /// Its thread's stack (not RLIMIT_STACK's 8 MiB, all resident under mlockall): each of the
  /// daemon's ordinary threads touched about 13 KiB, the control socket's serving commands.
  static constexpr std::size_t kStackBytes = 64u << 10;
  std::atomic<bool> stop_{false};
  hal::Thread thread_;
};

}  // namespace gazestab::app
