// After start the loop allocates nothing: 10 000 cycles of the whole cycle (simulated plant,
// transport, controller: drain, kinematics, estimation, stabilization, command encoding) with
// every operator new and every malloc counted, and Eigen's run-time malloc check armed.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "lockstep_support.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::uint64_t> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

// Every C allocation of the process, libstdc++'s operator new included, ends up here.
extern "C" void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(std::size_t n) {
  count();
  if (void* p = __libc_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

namespace gazestab::test {
namespace {

class Allocation : public ::testing::TestWithParam<std::pair<est::Source, stab::Law>> {};

TEST_P(Allocation, TenThousandCyclesAllocateNothing) {
  auto s = sim_settings();
  s.controller.estimation.source = GetParam().first;
  s.controller.stabilization.law = GetParam().second;
  app::TorsoScript script;
  script.self_motion = true;
  script.push_amplitude_deg = 5.0;
  app::LockstepSim sim(s.robot, s.controller, app::to_sim_params(s, 0), 4, script);
  sim.enable();
  sim.run_until(4.2);  // IMU configured, bias calibrated, the torso starting to move
  ASSERT_EQ(sim.controller().phase(), loop::Phase::running);

  Eigen::internal::set_is_malloc_allowed(false);
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 10000; ++i) sim.step();
  g_counting = false;
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(g_allocations.load(), 0u);
  EXPECT_EQ(sim.controller().report().safe, loop::SafeReason::none);  // it really stabilized
}

INSTANTIATE_TEST_SUITE_P(
    Modes, Allocation,
    ::testing::Values(std::pair{est::Source::kff, stab::Law::decoupled},
                      std::pair{est::Source::ifb, stab::Law::decoupled},
                      std::pair{est::Source::fused, stab::Law::full},
                      std::pair{est::Source::fused, stab::Law::eyes_only}));

TEST(AllocationCounter, SeesAnAllocation) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new int(3);
  void* q = std::malloc(16);
  g_counting = false;
  delete p;
  std::free(q);
  EXPECT_EQ(g_allocations.load(), 2u);
}

TEST(AllocationDeathTest, EigenCheckIsArmedInThisBuild) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd m(8, 8);
        m.setZero();
      },
      "Eigen check failed");
}

}  // namespace
}  // namespace gazestab::test
