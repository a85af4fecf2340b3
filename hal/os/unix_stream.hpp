// Unix-domain stream sockets at a filesystem path: the listener of the control socket, its
// connections and the client's side. Who may connect is who may write the socket file (Linux
// checks write permission on connect(2)): the listener creates it with mode 0660.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace gazestab::hal {

/// A connected stream (accepted or connected), closed on destruction.
class UnixStream {
 public:
  UnixStream() = default;
  explicit UnixStream(int fd) noexcept : fd_(fd) {}
  UnixStream(UnixStream&& other) noexcept;
  UnixStream& operator=(UnixStream&& other) noexcept;
  UnixStream(const UnixStream&) = delete;
  UnixStream& operator=(const UnixStream&) = delete;
  ~UnixStream();

  bool is_open() const noexcept { return fd_ >= 0; }
  int fd() const noexcept { return fd_; }
  /// Bytes read into `buffer`; 0: the peer closed; -1: nothing now (non-blocking) or an error
  /// (errno kept).
  std::ptrdiff_t read(std::span<char> buffer) const noexcept;
  /// Writes all of `text`, waiting for room up to `timeout_ms` in all; false on error or timeout.
  bool write_all(std::string_view text, int timeout_ms) const noexcept;
  /// Waits up to `timeout_ms` for bytes (or the peer's close); false on timeout.
  bool wait_readable(int timeout_ms) const noexcept;

 private:
  int fd_ = -1;
};

/// A listening socket bound at `path`, unlinked on destruction.
class UnixListener {
 public:
  /// Binds and listens at `path` with mode 0660. A stale socket file there (nobody accepts on
  /// it) is replaced; a live one, or a file that is not a socket, is refused. Throws
  /// std::runtime_error naming the path, the step and the errno text.
  explicit UnixListener(std::string path);
  UnixListener(const UnixListener&) = delete;
  UnixListener& operator=(const UnixListener&) = delete;
  ~UnixListener();

  int fd() const noexcept { return fd_; }
  const std::string& path() const noexcept { return path_; }
  /// A pending connection (non-blocking), or a closed stream when none.
  UnixStream accept() const noexcept;

 private:
  std::string path_;
  int fd_ = -1;
};

/// Connects to the socket at `path`. Throws std::runtime_error naming the path and the errno
/// text (no such file, connection refused: no daemon listens, permission denied).
UnixStream connect_unix(const std::string& path);

/// poll(2) for input on `fds` up to `timeout_ms`; `ready[i]` says fds[i] has input or hung up.
/// -1 on error (errno kept), else the number ready.
int poll_readable(std::span<const int> fds, std::span<bool> ready, int timeout_ms) noexcept;

}  // namespace gazestab::hal
