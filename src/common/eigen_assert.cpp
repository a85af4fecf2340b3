#include <cstdlib>

#include "common/eigen_config.hpp"
#include "common/message.hpp"

namespace gazestab {

void eigen_assert_failed(const char* condition, const char* file, int line) noexcept {
  say_to_stderr(Priority::error, "gazestab: Eigen check failed at {}:{}: {}", file, line, condition);
  std::abort();
}

}  // namespace gazestab
