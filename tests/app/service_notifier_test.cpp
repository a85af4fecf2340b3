// The daemon's word to systemd: READY=1 once the cycle counter moves, WATCHDOG=1 each half
// interval only while it moves, STOPPING=1 at the end; and the journal priority of its lines.
#include <gtest/gtest.h>

#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "app/service_notifier.hpp"
#include "common/child_process.hpp"
#include "common/message.hpp"
#include "os/clock.hpp"

namespace gazestab::app {
namespace {

constexpr std::int64_t kMs = hal::kNsPerMs;

TEST(NotifySchedule, ReadyOnceTheCounterMovesThenAWatchdogEachHalfIntervalWhileItMoves) {
  NotifySchedule s(std::optional<std::int64_t>{100'000});  // 100 ms: pings 50 ms apart
  EXPECT_EQ(s.look_period_ns(), 10 * kMs);
  auto d = s.step(0, 0);
  EXPECT_FALSE(d.ready || d.watchdog) << "no cycle yet";
  d = s.step(0, 500 * kMs);
  EXPECT_FALSE(d.ready || d.watchdog) << "still no cycle";
  d = s.step(3, 510 * kMs);
  EXPECT_TRUE(d.ready);
  EXPECT_FALSE(d.watchdog);
  EXPECT_FALSE(s.step(10, 540 * kMs).watchdog) << "before half the interval";
  EXPECT_TRUE(s.step(12, 560 * kMs).watchdog);
  EXPECT_FALSE(s.step(12, 620 * kMs).watchdog) << "the counter stood still since the last ping";
  EXPECT_FALSE(s.step(12, 900 * kMs).watchdog) << "a stuck loop gets no watchdog";
  EXPECT_TRUE(s.step(13, 910 * kMs).watchdog) << "cycling again";
  EXPECT_FALSE(s.step(14, 911 * kMs).ready) << "READY only once";
}

TEST(NotifySchedule, WithoutAWatchdogOnlyReady) {
  NotifySchedule s(std::nullopt);
  EXPECT_EQ(s.look_period_ns(), 50 * kMs);
  EXPECT_TRUE(s.step(1, 0).ready);
  for (std::uint32_t c = 2; c < 100; ++c) EXPECT_FALSE(s.step(c, c * 1000 * kMs).watchdog);
}

/// The service manager's socket in a temporary directory.
class NotifyListener {
 public:
  NotifyListener() {
    char pattern[] = "/tmp/gazestab-notifier-XXXXXX";
    dir_ = ::mkdtemp(pattern);
    path_ = (dir_ / "notify").string();
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path_.c_str(), sizeof a.sun_path - 1);
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~NotifyListener() {
    ::close(fd_);
    std::filesystem::remove_all(dir_);
  }
  /// The next datagram within `timeout_ms`, "" when none.
  std::string receive(int timeout_ms = 5000) const {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return "";
    char buffer[64];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : "";
  }
  const std::string& path() const { return path_; }
  bool bound() const { return bound_; }

 private:
  std::filesystem::path dir_;
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

/// A control loop's counter, advanced every millisecond from a thread while it lives.
class Cycling {
 public:
  explicit Cycling(std::atomic<std::uint32_t>& cycles)
      : thread_([this, &cycles] {
          while (!done_.load()) {
            cycles.fetch_add(1);
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
          }
        }) {}
  ~Cycling() {
    done_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

TEST(ServiceNotifier, ReadyWatchdogWhileCyclingNoneWhenStuckStoppingAtTheEnd) {
  const NotifyListener listener;
  ASSERT_TRUE(listener.bound());
  std::atomic<std::uint32_t> cycles{0};
  ServiceNotifier notifier(hal::NotifySocket(listener.path()), 40'000, cycles);  // pings 20 ms apart
  {
    const Cycling loop(cycles);
    EXPECT_EQ(listener.receive(), "READY=1");
    EXPECT_EQ(listener.receive(), "WATCHDOG=1");
    EXPECT_EQ(listener.receive(), "WATCHDOG=1");
  }
  // The counter stands still now: after the pings already due, none (the schedule's own test
  // says when exactly; here the socket's side).
  int late = 0;
  while (late < 10 && listener.receive(500) == "WATCHDOG=1") ++late;
  EXPECT_LE(late, 1) << "watchdog pings while the counter stood still (500 ms would hold 25)";
  {
    const Cycling loop(cycles);
    EXPECT_EQ(listener.receive(), "WATCHDOG=1") << "cycling again";
  }
  notifier.stopping();
  std::string last;
  for (std::string m = listener.receive(200); !m.empty(); m = listener.receive(200)) last = m;
  EXPECT_EQ(last, "STOPPING=1");
  EXPECT_EQ(notifier.send_failures(), 0U);
}

TEST(ServiceNotifier, NothingWithoutASocket) {
  std::atomic<std::uint32_t> cycles{5};
  ServiceNotifier notifier(hal::NotifySocket(""), 40'000, cycles);
  notifier.stopping();
  EXPECT_EQ(notifier.send_failures(), 0U);
}

TEST(JournalPriority, EachLineCarriesItsPrefixOnlyForTheJournal) {
  EXPECT_EQ(with_priority(Priority::warning, "gazestab: IMU: port not open", true), "<4>gazestab: IMU: port not open\n");
  EXPECT_EQ(with_priority(Priority::error, "gazestab: refused: x\n", true), "<3>gazestab: refused: x\n");
  EXPECT_EQ(with_priority(Priority::info, "stopped\ncycles 3\nwake-up", true), "<6>stopped\n<6>cycles 3\n<6>wake-up\n");
  EXPECT_EQ(with_priority(Priority::warning, "stopped\ncycles 3", false), "stopped\ncycles 3\n");
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// `gazestab check-config` with stderr or stdout to `file` and JOURNAL_STREAM naming `journal`.
std::string check_config_output(const std::string& settings, const std::filesystem::path& file,
                                const std::filesystem::path& journal, bool to_stderr) {
  std::ofstream(file).close();
  std::ofstream(journal).close();
  struct stat st {};
  ::stat(journal.c_str(), &st);
  std::string value = std::to_string(st.st_dev);
  value += ':';
  value += std::to_string(st.st_ino);
  ::setenv("JOURNAL_STREAM", value.c_str(), 1);
  {
    test::ChildProcess child({GAZESTAB_EXE, "check-config", settings},
                             to_stderr ? test::ChildIo{"", file.string(), false, false} : test::stdout_to(file.string()));
    child.wait_exit(30000);
  }
  ::unsetenv("JOURNAL_STREAM");
  return read_text(file);
}

TEST(JournalPriority, TheDaemonsLinesCarryItOnlyWhenTheirStreamIsTheJournal) {
  char pattern[] = "/tmp/gazestab-journal-XXXXXX";
  const std::filesystem::path dir = ::mkdtemp(pattern);
  const std::string missing = (dir / "missing.toml").string();
  const std::string settings = std::string(GAZESTAB_SOURCE_DIR) + "/config/gazestab.toml";
  const auto err = dir / "stderr.txt";
  EXPECT_EQ(check_config_output(missing, err, err, true).rfind("<3>gazestab: ", 0), 0U) << read_text(err);
  const auto out = dir / "stdout.txt";
  EXPECT_EQ(check_config_output(settings, out, out, false), "<6>" + settings + ": ok\n");
  EXPECT_EQ(check_config_output(settings, out, dir / "elsewhere", false), settings + ": ok\n")
      << "JOURNAL_STREAM names another file: no prefix";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gazestab::app
