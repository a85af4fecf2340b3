// The NOTIFY_SOCKET datagrams reach a socket bound where the address names (a path, or an
// abstract "@" name); WATCHDOG_USEC/WATCHDOG_PID and JOURNAL_STREAM are read as sd-daemon says.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

#include "os/service_manager.hpp"

namespace gazestab::hal {
namespace {

/// A datagram socket bound at `address` (a leading '@' = abstract), as the service manager has.
class Listener {
 public:
  explicit Listener(const std::string& address) : fd_(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, address.data(), address.size());
    socklen_t size = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address.size() + 1);
    if (address.front() == '@') {
      a.sun_path[0] = '\0';
      --size;
    }
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), size) == 0;
  }
  ~Listener() { ::close(fd_); }
  bool bound() const { return bound_; }
  /// The next datagram, "" when none comes within 5 s.
  std::string receive() const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 5000) != 1) return "";
    char buffer[256];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : "";
  }

 private:
  int fd_;
  bool bound_ = false;
};

/// "<device>:<inode>" as JOURNAL_STREAM spells it ("" device: ":<inode>").
std::string device_inode(const std::string& device, std::uint64_t inode) {
  std::string text = device;
  text += ':';
  text += std::to_string(inode);
  return text;
}

std::filesystem::path temp_dir() {
  char pattern[] = "/tmp/gazestab-notify-XXXXXX";
  return ::mkdtemp(pattern);
}

TEST(NotifySocket, SendsADatagramToAPathSocket) {
  const auto dir = temp_dir();
  const std::string path = (dir / "notify").string();
  const Listener listener(path);
  ASSERT_TRUE(listener.bound()) << path;
  const NotifySocket socket(path);
  ASSERT_TRUE(socket.enabled());
  EXPECT_TRUE(socket.send("READY=1"));
  EXPECT_EQ(listener.receive(), "READY=1");
  EXPECT_TRUE(socket.send("WATCHDOG=1"));
  EXPECT_EQ(listener.receive(), "WATCHDOG=1");
  std::filesystem::remove_all(dir);
}

TEST(NotifySocket, SendsToAnAbstractSocketFromTheEnvironment) {
  const std::string name = "@gazestab-notify-test-" + std::to_string(::getpid());
  const Listener listener(name);
  ASSERT_TRUE(listener.bound());
  ::setenv("NOTIFY_SOCKET", name.c_str(), 1);
  const NotifySocket socket = NotifySocket::from_environment();
  ::unsetenv("NOTIFY_SOCKET");
  ASSERT_TRUE(socket.enabled());
  EXPECT_TRUE(socket.send("STOPPING=1"));
  EXPECT_EQ(listener.receive(), "STOPPING=1");
}

TEST(NotifySocket, IsDisabledWithoutAUsableAddress) {
  ::unsetenv("NOTIFY_SOCKET");
  EXPECT_FALSE(NotifySocket::from_environment().enabled());
  const std::string too_long(200, '/');
  for (const char* address : {"", "relative/path", "@", too_long.c_str()}) {
    const NotifySocket socket(address);
    EXPECT_FALSE(socket.enabled()) << address;
    EXPECT_FALSE(socket.send("READY=1")) << address;
  }
}

TEST(NotifySocket, ASocketNobodyListensOnRefusesTheSend) {
  const NotifySocket socket("/nonexistent/gazestab/notify");
  ASSERT_TRUE(socket.enabled());
  EXPECT_FALSE(socket.send("READY=1"));
}

TEST(Watchdog, IntervalFromWatchdogUsecForThisProcessOnly) {
  ::unsetenv("WATCHDOG_PID");
  ::unsetenv("WATCHDOG_USEC");
  EXPECT_FALSE(watchdog_interval_us().has_value());
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  EXPECT_EQ(watchdog_interval_us(), 2000000);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  EXPECT_EQ(watchdog_interval_us(), 2000000);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);
  EXPECT_FALSE(watchdog_interval_us().has_value()) << "another process's watchdog";
  ::unsetenv("WATCHDOG_PID");
  for (const char* bad : {"", "0", "-5", "12x", "x"}) {
    ::setenv("WATCHDOG_USEC", bad, 1);
    EXPECT_FALSE(watchdog_interval_us().has_value()) << bad;
  }
  ::unsetenv("WATCHDOG_USEC");
}

TEST(JournalStream, MatchesTheDeviceAndInodeOfTheFd) {
  const auto dir = temp_dir();
  const int fd = ::open((dir / "stream").c_str(), O_CREAT | O_WRONLY | O_CLOEXEC, 0600);
  const int other = ::open((dir / "other").c_str(), O_CREAT | O_WRONLY | O_CLOEXEC, 0600);
  ASSERT_GE(fd, 0);
  struct stat st {};
  ASSERT_EQ(::fstat(fd, &st), 0);
  ::unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(is_journal_stream(fd));
  const std::string device = std::to_string(st.st_dev);
  const std::string value = device_inode(device, st.st_ino);
  ::setenv("JOURNAL_STREAM", value.c_str(), 1);
  EXPECT_TRUE(is_journal_stream(fd));
  EXPECT_FALSE(is_journal_stream(other)) << "another file";
  for (const std::string& bad : {device_inode(device, st.st_ino + 1), std::to_string(st.st_ino), value + "x",
                                 device_inode("", st.st_ino)}) {
    ::setenv("JOURNAL_STREAM", bad.c_str(), 1);
    EXPECT_FALSE(is_journal_stream(fd)) << bad;
  }
  ::unsetenv("JOURNAL_STREAM");
  ::close(fd);
  ::close(other);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gazestab::hal
