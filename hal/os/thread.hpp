// An ordinary thread with a stack of a chosen size, for the daemon's threads beside the control
// thread (the log, the control socket, the supervisor, the service notifier). std::thread takes
// RLIMIT_STACK's size (8 MiB by default), and under mlockall every byte of it is resident.
#pragma once

#include <pthread.h>

#include <cstddef>
#include <functional>
#include <memory>

namespace gazestab::hal {

/// `stack_bytes`, raised to the system's minimum thread stack (_SC_THREAD_STACK_MIN: 16 KiB on
/// x86-64, 128 KiB on arm64), below which pthread_attr_setstacksize refuses.
std::size_t at_least_minimum_stack(std::size_t stack_bytes) noexcept;

class Thread {
 public:
  /// No thread.
  Thread() noexcept = default;
  /// Runs `body` on a new thread whose stack is `stack_bytes` (at least the system's minimum).
  /// Throws std::system_error when the thread cannot be created.
  Thread(std::size_t stack_bytes, std::function<void()> body);
  /// Joins a running thread first.
  Thread& operator=(Thread&& other) noexcept;
  Thread(Thread&& other) noexcept;
  Thread(const Thread&) = delete;
  Thread& operator=(const Thread&) = delete;
  /// Joins.
  ~Thread();

  bool joinable() const noexcept { return body_ != nullptr; }
  void join() noexcept;

 private:
  std::unique_ptr<std::function<void()>> body_;  ///< where the thread finds it: stays put
  pthread_t thread_{};
};

}  // namespace gazestab::hal
