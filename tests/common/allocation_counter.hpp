// Counts every heap allocation of the test process while an AllocationCounter is alive: global
// operator new / new[] and the C allocator (malloc, calloc, realloc) are replaced, so C
// libraries are caught too. Defines those functions: include it from exactly ONE source file of
// a test executable.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);

namespace gazestab::test {

inline std::atomic<int> g_counting_scopes{0};
inline std::atomic<std::uint64_t> g_allocations{0};

inline void note_allocation() {
  if (g_counting_scopes.load(std::memory_order_relaxed) > 0) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}

/// Allocations counted from construction to count().
class AllocationCounter {
 public:
  AllocationCounter() : start_(g_allocations.load()) { ++g_counting_scopes; }
  ~AllocationCounter() { --g_counting_scopes; }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  std::uint64_t count() const { return g_allocations.load() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace gazestab::test

extern "C" void* malloc(std::size_t n) {
  gazestab::test::note_allocation();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  gazestab::test::note_allocation();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  gazestab::test::note_allocation();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(std::size_t n) {
  gazestab::test::note_allocation();
  if (void* p = __libc_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
