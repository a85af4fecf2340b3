#include "os/executable.hpp"

#include <system_error>

namespace gazestab::hal {

std::filesystem::path executable_path() {
  std::error_code error;
  auto path = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path{} : path;
}

}  // namespace gazestab::hal
