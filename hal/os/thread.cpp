#include "os/thread.hpp"

#include <unistd.h>

#include <algorithm>
#include <system_error>
#include <utility>

namespace gazestab::hal {
namespace {

void* run_body(void* body) {
  (*static_cast<std::function<void()>*>(body))();
  return nullptr;
}

}  // namespace

std::size_t at_least_minimum_stack(std::size_t stack_bytes) noexcept {
  return std::max(stack_bytes, static_cast<std::size_t>(std::max(sysconf(_SC_THREAD_STACK_MIN), 16384L)));
}

Thread::Thread(std::size_t stack_bytes, std::function<void()> body)
    : body_(std::make_unique<std::function<void()>>(std::move(body))) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  int error = pthread_attr_setstacksize(&attr, at_least_minimum_stack(stack_bytes));
  if (error == 0) error = pthread_create(&thread_, &attr, &run_body, body_.get());
  pthread_attr_destroy(&attr);
  if (error != 0) {
    body_.reset();
    throw std::system_error(error, std::generic_category(), "pthread_create");
  }
}

Thread::Thread(Thread&& other) noexcept
    : body_(std::move(other.body_)), thread_(std::exchange(other.thread_, pthread_t{})) {}

Thread& Thread::operator=(Thread&& other) noexcept {
  if (this != &other) {
    join();
    body_ = std::move(other.body_);
    thread_ = std::exchange(other.thread_, pthread_t{});
  }
  return *this;
}

Thread::~Thread() { join(); }

void Thread::join() noexcept {
  if (!joinable()) return;
  pthread_join(thread_, nullptr);
  body_.reset();
}

}  // namespace gazestab::hal
