// hal::Thread: the stack it asks for (not RLIMIT_STACK's 8 MiB), and std::thread's ownership
// rules without its terminate: a moved thread runs on, destruction and assignment join.
#include "os/thread.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>

namespace gazestab::hal {
namespace {

std::size_t own_stack_bytes() {
  pthread_attr_t attr;
  std::size_t bytes = 0;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  pthread_attr_getstacksize(&attr, &bytes);
  pthread_attr_destroy(&attr);
  return bytes;
}

TEST(Thread, RunsOnAStackOfTheAskedSize) {
  constexpr std::size_t kAsked = 192u << 10;
  std::size_t seen = 0;
  Thread thread(kAsked, [&] { seen = own_stack_bytes(); });
  thread.join();
  EXPECT_FALSE(thread.joinable());
  EXPECT_GE(seen, kAsked);
  EXPECT_LT(seen, kAsked + (64u << 10));  // a page or two of rounding, never the 8 MiB default
}

TEST(Thread, AMovedThreadRunsOnAndEveryOwnerJoins) {
  std::atomic<int> runs{0};
  {
    Thread first(64u << 10, [&] { ++runs; });
    Thread second(std::move(first));
    EXPECT_FALSE(first.joinable());
    EXPECT_TRUE(second.joinable());
    Thread third;
    third = std::move(second);
    third = Thread(64u << 10, [&] { ++runs; });  // joins the thread it held
  }
  EXPECT_EQ(runs.load(), 2);
}

TEST(Thread, ATinyStackIsRaisedToTheSystemMinimum) {
  std::size_t seen = 0;
  Thread thread(1, [&] { seen = own_stack_bytes(); });
  thread.join();
  EXPECT_GE(seen, static_cast<std::size_t>(sysconf(_SC_THREAD_STACK_MIN)));
}

}  // namespace
}  // namespace gazestab::hal
