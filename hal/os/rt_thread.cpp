#include "os/rt_thread.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "os/thread.hpp"

namespace gazestab::hal {
namespace {

std::string errno_text(const char* what, int err) {
  return std::string(what) + ": " + std::strerror(err);
}

struct ThreadStart {
  const std::function<void()>* body;
  std::size_t prefault_bytes;
  std::size_t used_bytes = 0;  ///< out: how deep the body's stack went
};

constexpr unsigned char kStackPaint = 0xA5;

// Paints the stack below this frame once: its pages are resident before the first cycle, and
// the deepest byte the body writes shows afterwards. Returns the painted region's lowest byte.
[[gnu::noinline]] std::uintptr_t prefault_stack(std::size_t bytes) {
  auto* const region = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; ++i) region[i] = kStackPaint;
  return reinterpret_cast<std::uintptr_t>(region);
}

// The painted bytes the body overwrote, from the region's top down to the deepest one.
[[gnu::noinline, gnu::no_sanitize_address]] std::size_t painted_bytes_used(std::uintptr_t lowest,
                                                                            std::size_t bytes) {
  const auto* const region = reinterpret_cast<const volatile unsigned char*>(lowest);
  std::size_t untouched = 0;
  while (untouched < bytes && region[untouched] == kStackPaint) ++untouched;
  return bytes - untouched;
}

void* thread_entry(void* arg) {
  auto* start = static_cast<ThreadStart*>(arg);
  const std::uintptr_t painted = prefault_stack(start->prefault_bytes);
  (*start->body)();
  start->used_bytes = painted_bytes_used(painted, start->prefault_bytes);
  return nullptr;
}

bool start_and_join(pthread_attr_t* attr, ThreadStart& start) {
  pthread_t thread{};
  if (pthread_create(&thread, attr, &thread_entry, &start) != 0) return false;
  pthread_join(thread, nullptr);
  return true;
}

}  // namespace

void use_one_malloc_arena() noexcept { mallopt(M_ARENA_MAX, 1); }

void lock_process_memory(const RtSettings& settings, RtReport& report) {
  if (!settings.lock_memory) return;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report.memory_locked = true;
  } else {
    report.warnings.push_back(errno_text("mlockall refused (memory may page out)", errno));
  }
  mallopt(M_TRIM_THRESHOLD, -1);
  mallopt(M_MMAP_MAX, 0);
  const std::unique_ptr<unsigned char[]> heap(new unsigned char[settings.prefault_heap_bytes]);
  for (std::size_t i = 0; i < settings.prefault_heap_bytes; i += 4096) {
    static_cast<volatile unsigned char*>(heap.get())[i] = 0;
  }
}

void run_rt_thread(const RtSettings& settings, RtReport& report,
                   const std::function<void()>& body) {
  ThreadStart start{&body, settings.prefault_stack_bytes};
  const std::size_t stack_bytes = at_least_minimum_stack(settings.prefault_stack_bytes + kStackSlackBytes);
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, stack_bytes);
  if (settings.priority > 0) {
    sched_param param{};
    param.sched_priority = settings.priority;
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    pthread_attr_setschedparam(&attr, &param);
  }
  if (settings.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(settings.cpu), &set);
    if (pthread_attr_setaffinity_np(&attr, sizeof(set), &set) == 0) report.pinned = true;
  }
  report.fifo = settings.priority > 0;
  if (!start_and_join(&attr, start)) {
    report.warnings.push_back(
        "SCHED_FIFO priority " + std::to_string(settings.priority) + " or CPU " +
        std::to_string(settings.cpu) +
        " refused (need CAP_SYS_NICE / LimitRTPRIO); running as an ordinary thread");
    report.fifo = false;
    report.pinned = false;
    pthread_attr_t plain;
    pthread_attr_init(&plain);
    pthread_attr_setstacksize(&plain, stack_bytes);
    start_and_join(&plain, start);
    pthread_attr_destroy(&plain);
  }
  pthread_attr_destroy(&attr);
  report.stack_used_bytes = start.used_bytes;
}

}  // namespace gazestab::hal
