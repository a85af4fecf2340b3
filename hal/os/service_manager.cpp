#include "os/service_manager.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>

namespace gazestab::hal {
namespace {

template <typename T>
bool parse_whole(std::string_view text, T& value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc{} && end == text.data() + text.size() && !text.empty();
}

std::string_view environment(const char* name) {
  const char* value = std::getenv(name);
  return value == nullptr ? std::string_view{} : std::string_view{value};
}

}  // namespace

NotifySocket NotifySocket::from_environment() { return NotifySocket(environment("NOTIFY_SOCKET")); }

NotifySocket::NotifySocket(std::string_view address) {
  const bool abstract = !address.empty() && address.front() == '@';
  const bool path = !address.empty() && address.front() == '/';
  if ((!abstract && !path) || address.size() < 2 || address.size() >= sizeof(address_.sun_path)) return;
  address_.sun_family = AF_UNIX;
  std::memcpy(address_.sun_path, address.data(), address.size());
  if (abstract) address_.sun_path[0] = '\0';  // an abstract name: no terminating NUL counted
  address_size_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address.size() + (abstract ? 0 : 1));
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
}

NotifySocket::NotifySocket(NotifySocket&& other) noexcept
    : fd_(other.fd_), address_(other.address_), address_size_(other.address_size_) {
  other.fd_ = -1;
}

NotifySocket::~NotifySocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool NotifySocket::send(std::string_view state) const noexcept {
  if (fd_ < 0) return false;
  const ssize_t sent = ::sendto(fd_, state.data(), state.size(), MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address_), address_size_);
  return sent == static_cast<ssize_t>(state.size());
}

std::optional<std::int64_t> watchdog_interval_us() {
  std::int64_t usec = 0;
  if (!parse_whole(environment("WATCHDOG_USEC"), usec) || usec <= 0) return std::nullopt;
  const std::string_view pid_text = environment("WATCHDOG_PID");
  pid_t pid = 0;
  if (!pid_text.empty() && (!parse_whole(pid_text, pid) || pid != ::getpid())) return std::nullopt;
  return usec;
}

bool is_journal_stream(int fd) {
  const std::string_view value = environment("JOURNAL_STREAM");
  const auto colon = value.find(':');
  std::uint64_t device = 0;
  std::uint64_t inode = 0;
  if (colon == std::string_view::npos || !parse_whole(value.substr(0, colon), device) ||
      !parse_whole(value.substr(colon + 1), inode)) {
    return false;
  }
  struct stat st {};
  return ::fstat(fd, &st) == 0 && st.st_dev == device && st.st_ino == inode;
}

}  // namespace gazestab::hal
