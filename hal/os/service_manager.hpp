// The service manager's side channels (systemd; see sd_notify(3), sd_watchdog_enabled(3),
// sd_journal_stream_fd(3)): the NOTIFY_SOCKET datagram socket, the watchdog interval, and whether a
// standard stream is the journal. Written by hand: no libsystemd.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <cstdint>
#include <optional>
#include <string_view>

namespace gazestab::hal {

/// The NOTIFY_SOCKET datagram socket: a filesystem path ("/run/systemd/notify") or an abstract
/// name ("@..."). Opened at start-up; send() is real-time safe (one sendto, no allocation).
class NotifySocket {
 public:
  /// From $NOTIFY_SOCKET; not enabled() when it is unset, not a path or "@" name, or too long.
  static NotifySocket from_environment();
  /// `address` as NOTIFY_SOCKET would give it; empty = disabled.
  explicit NotifySocket(std::string_view address);
  NotifySocket(NotifySocket&& other) noexcept;
  NotifySocket& operator=(NotifySocket&&) = delete;
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  ~NotifySocket();

  bool enabled() const noexcept { return fd_ >= 0; }
  /// One datagram, e.g. "READY=1". false (errno kept) when disabled or not sent.
  bool send(std::string_view state) const noexcept;

 private:
  int fd_ = -1;
  sockaddr_un address_{};
  socklen_t address_size_ = 0;
};

/// $WATCHDOG_USEC when the service manager's watchdog is on for this process ($WATCHDOG_PID, when
/// set, is our pid); none otherwise.
std::optional<std::int64_t> watchdog_interval_us();

/// True when `fd` is the journal's stream: $JOURNAL_STREAM ("<device>:<inode>") names the device
/// and inode fstat(fd) gives. Then a line may start with a "<N>" syslog priority prefix.
bool is_journal_stream(int fd);

}  // namespace gazestab::hal
