#include <cstdio>
#include <cstdlib>

#include "common/eigen_config.hpp"

namespace gazestab {

void eigen_assert_failed(const char* condition, const char* file, int line) noexcept {
  std::fprintf(stderr, "gazestab: Eigen check failed at %s:%d: %s\n", file, line, condition);
  std::abort();
}

}  // namespace gazestab
