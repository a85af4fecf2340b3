// Force-included before every translation unit that links gazestab_eigen (see CMakeLists.txt).
// Eigen's own eigen_assert vanishes under NDEBUG; ours stays, so EIGEN_RUNTIME_NO_MALLOC keeps
// catching heap allocations in Release builds, where the loop actually runs.
#pragma once

#ifdef __cplusplus
namespace gazestab {
[[noreturn]] void eigen_assert_failed(const char* condition, const char* file, int line) noexcept;
}  // namespace gazestab

#ifndef eigen_assert
#define eigen_assert(x) \
  ((x) ? static_cast<void>(0) : ::gazestab::eigen_assert_failed(#x, __FILE__, __LINE__))
#endif
#endif
