// An ordinary thread that services a transport (loop::Transport::service(): re-opens a closed or
// lost IMU port) every `period` until destroyed. Never the control thread.
#pragma once

#include <atomic>
#include <chrono>
#include <thread>

#include "loop/transport.hpp"

namespace gazestab::app {

class Supervisor {
 public:
  Supervisor(loop::Transport& transport, std::chrono::milliseconds period)
      : thread_([this, &transport, period] {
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
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace gazestab::app
