#include "os/unix_stream.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace gazestab::hal {
namespace {

[[noreturn]] void fail(const std::string& path, const char* step, int error) {
  throw std::runtime_error(path + ": " + step + ": " + std::strerror(error));
}

sockaddr_un address_of(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(a.sun_path)) {
    throw std::runtime_error(path + ": a socket path must have 1.." +
                             std::to_string(sizeof(a.sun_path) - 1) + " characters");
  }
  std::memcpy(a.sun_path, path.data(), path.size());
  return a;
}

int stream_socket(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) fail(path, "socket", errno);
  return fd;
}

/// 0 when connected, else connect's errno.
int try_connect(int fd, const sockaddr_un& a) {
  return ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0 ? 0 : errno;
}

/// Removes a socket file nobody accepts on; refuses a live socket or another kind of file.
void remove_stale(const std::string& path, const sockaddr_un& a) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return;  // nothing there
  if (!S_ISSOCK(st.st_mode)) throw std::runtime_error(path + ": exists and is not a socket");
  const UnixStream probe(stream_socket(path));
  const int error = try_connect(probe.fd(), a);
  if (error == 0) throw std::runtime_error(path + ": another process listens on it");
  if (error != ECONNREFUSED) fail(path, "checking the existing socket", error);
  if (::unlink(path.c_str()) != 0) fail(path, "removing the stale socket", errno);
}

}  // namespace

UnixStream::UnixStream(UnixStream&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UnixStream& UnixStream::operator=(UnixStream&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

UnixStream::~UnixStream() {
  if (fd_ >= 0) ::close(fd_);
}

std::ptrdiff_t UnixStream::read(std::span<char> buffer) const noexcept {
  const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
  return n < 0 ? -1 : static_cast<std::ptrdiff_t>(n);
}

bool UnixStream::write_all(std::string_view text, int timeout_ms) const noexcept {
  while (!text.empty()) {
    const ssize_t n = ::send(fd_, text.data(), text.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) {
      text.remove_prefix(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
  }
  return true;
}

bool UnixStream::wait_readable(int timeout_ms) const noexcept {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0;
}

UnixListener::UnixListener(std::string path) : path_(std::move(path)) {
  const sockaddr_un a = address_of(path_);
  remove_stale(path_, a);
  fd_ = stream_socket(path_);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
    const int error = errno;
    ::close(fd_);
    fail(path_, "bind", error);
  }
  // Owner and group only: a person or a module commands the head only with the group's rights.
  if (::chmod(path_.c_str(), 0660) != 0 || ::listen(fd_, 8) != 0 ||
      ::fcntl(fd_, F_SETFL, O_NONBLOCK) != 0) {
    const int error = errno;
    ::close(fd_);
    ::unlink(path_.c_str());
    fail(path_, "listen", error);
  }
}

UnixListener::~UnixListener() {
  ::close(fd_);
  ::unlink(path_.c_str());
}

UnixStream UnixListener::accept() const noexcept {
  return UnixStream(::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
}

UnixStream connect_unix(const std::string& path) {
  const sockaddr_un a = address_of(path);
  UnixStream stream(stream_socket(path));
  if (const int error = try_connect(stream.fd(), a); error != 0) fail(path, "connect", error);
  return stream;
}

int poll_readable(std::span<const int> fds, std::span<bool> ready, int timeout_ms) noexcept {
  std::array<pollfd, 64> p{};
  const std::size_t n = std::min(fds.size(), p.size());
  for (std::size_t i = 0; i < n; ++i) p[i] = {fds[i], POLLIN, 0};
  const int count = ::poll(p.data(), n, timeout_ms);
  for (std::size_t i = 0; i < n && i < ready.size(); ++i) {
    ready[i] = count > 0 && (p[i].revents & (POLLIN | POLLHUP | POLLERR)) != 0;
  }
  return count;
}

}  // namespace gazestab::hal
