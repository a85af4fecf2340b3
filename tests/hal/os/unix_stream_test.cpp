// The control socket's OS side: the listener's file mode, a stale socket file replaced, a live
// socket or another file refused, connect's errno text, and bytes both ways.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "os/unix_stream.hpp"

namespace gazestab::hal {
namespace {

namespace fs = std::filesystem;

class UnixStreamTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gazestab-us-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string refusal(const std::string& path) {
  try {
    const UnixListener l(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

TEST_F(UnixStreamTest, ListensWithMode0660AndRemovesTheFileAtTheEnd) {
  const auto p = path("a.sock");
  {
    const UnixListener listener(p);
    struct stat st {};
    ASSERT_EQ(::lstat(p.c_str(), &st), 0);
    EXPECT_TRUE(S_ISSOCK(st.st_mode));
    EXPECT_EQ(st.st_mode & 0777, 0660u);
  }
  EXPECT_FALSE(fs::exists(p));
}

TEST_F(UnixStreamTest, CarriesBytesBothWays) {
  const auto p = path("b.sock");
  const UnixListener listener(p);
  const UnixStream client = connect_unix(p);
  UnixStream server;
  for (int i = 0; i < 100 && !server.is_open(); ++i) {
    server = listener.accept();
    if (!server.is_open()) ::usleep(1000);
  }
  ASSERT_TRUE(server.is_open());
  ASSERT_TRUE(client.write_all("status\n", 1000));
  ASSERT_TRUE(server.wait_readable(1000));
  std::array<char, 64> buffer{};
  const auto n = server.read(buffer);
  ASSERT_EQ(n, 7);
  EXPECT_EQ(std::string(buffer.data(), 7), "status\n");
  EXPECT_EQ(listener.accept().is_open(), false);  // nothing pending: no block
}

/// What a killed daemon leaves: a socket file bound once, nobody listening on it.
void make_stale_socket(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  path.copy(a.sun_path, sizeof(a.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)), 0);
  ::close(fd);
}

TEST_F(UnixStreamTest, ReplacesAStaleSocketAndRefusesALiveOneOrAnotherFile) {
  const auto p = path("c.sock");
  make_stale_socket(p);
  ASSERT_TRUE(fs::is_socket(p));
  {
    const UnixListener replaced(p);
    EXPECT_NO_THROW(connect_unix(p));
    EXPECT_NE(refusal(p).find("another process listens on it"), std::string::npos);
  }
  const auto plain = path("plain");
  std::ofstream(plain) << "x";
  EXPECT_NE(refusal(plain).find("exists and is not a socket"), std::string::npos);
  EXPECT_TRUE(fs::exists(plain));  // left alone
  EXPECT_NE(refusal(path("no/such/dir.sock")).find("bind: No such file or directory"), std::string::npos);
  EXPECT_NE(refusal(std::string(200, 'x')).find("1..107 characters"), std::string::npos);
}

TEST_F(UnixStreamTest, ConnectNamesThePathAndTheErrno) {
  try {
    connect_unix(path("none.sock"));
    FAIL() << "connected to nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("none.sock: connect: No such file or directory"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gazestab::hal
