#include "os/cpu_latency.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace gazestab::hal {

int cpu_latency_access_error(std::string_view device) {
  return ::access(std::string(device).c_str(), W_OK) == 0 ? 0 : errno;
}

CpuLatencyRequest::~CpuLatencyRequest() {
  if (fd_ >= 0) ::close(fd_);
}

bool CpuLatencyRequest::hold(std::int32_t max_us, std::string_view device) {
  const std::string path(device);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    error_ = path + ": " + std::strerror(errno);
    return false;
  }
  if (::write(fd, &max_us, sizeof max_us) != static_cast<ssize_t>(sizeof max_us)) {
    error_ = path + ": write: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
  error_.clear();
  return true;
}

}  // namespace gazestab::hal
