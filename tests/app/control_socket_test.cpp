// The control socket end to end: `gazestab run --config config/sim.toml --control-socket X` (the
// simulated head, real time) commanded by `gazestab ctl`: source switches and disable/enable
// show in the next `status` (a command is answered once the loop applied it), hostile lines on a
// raw connection get error lines and the daemon carries on, the client's exit codes, a timing log
// started and stopped, the socket file gone after a clean stop. Deadlines are generous waits,
// never asserted durations.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/child_process.hpp"
#include "common/read_text.hpp"
#include "os/unix_stream.hpp"

namespace gazestab::test {
namespace {

namespace fs = std::filesystem;

struct Ctl {
  int status = -1;
  std::string out;
};

Ctl ctl(const std::vector<std::string>& args) {
  std::vector<std::string> argv{GAZESTAB_EXE, "ctl"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess child(argv, stdout_piped());
  std::size_t seen = 0;
  do {
    seen = child.output().size();
    child.read_available(200);
  } while (child.running() || child.output().size() != seen);
  return {child.wait(), child.output()};
}

bool has(const std::string& json, const std::string& member) { return json.find(member) != std::string::npos; }

class ControlSocket : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gazestab-ctl-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    socket_ = (dir_ / "ctl.sock").string();
    daemon_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{GAZESTAB_EXE, "run", "--config", GAZESTAB_SOURCE_DIR "/config/sim.toml",
                                 "--control-socket", socket_, "--duration", "120"},
        stdout_to((dir_ / "daemon.out").string()));
    ASSERT_TRUE(daemon_->started());
  }
  void TearDown() override {
    daemon_.reset();
    fs::remove_all(dir_);
  }

  /// Polls status until it contains `member` (or the wait ends); the last status.
  std::string status_until(const std::string& member, double wait_s) {
    std::string last;
    for (auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
         std::chrono::steady_clock::now() < end;) {
      const auto r = ctl({socket_, "status"});
      if (r.status == 0) last = r.out;
      if (has(last, member)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return last;
  }
  /// `gazestab ctl` with `request`, expected to succeed; then the first status after it.
  std::string command(const std::vector<std::string>& request) {
    std::vector<std::string> args{socket_};
    args.insert(args.end(), request.begin(), request.end());
    const auto r = ctl(args);
    EXPECT_EQ(r.status, 0) << request.front() << ": " << r.out;
    EXPECT_NE(r.out.find("applied at cycle"), std::string::npos) << r.out;
    return ctl({socket_, "status"}).out;
  }
  std::string daemon_output() { return read_text(dir_ / "daemon.out"); }

  fs::path dir_;
  std::string socket_;
  std::unique_ptr<ChildProcess> daemon_;
};

TEST_F(ControlSocket, SwitchesSourceAndEnableDisableOnARunningDaemon) {
  // sim.toml: fused, so the IMU is configured and the bias calibrated first (a few seconds).
  const std::string running = status_until(R"("stabilizing": true)", 60.0);
  ASSERT_TRUE(has(running, R"("stabilizing": true)")) << running << daemon_output();
  EXPECT_TRUE(has(running, R"("enabled": true)"));
  EXPECT_TRUE(has(running, R"("source": "fused")"));
  struct stat st {};
  ASSERT_EQ(::stat(socket_.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);  // owner and group only

  // Each reply comes once the loop applied it: the very next status shows it.
  std::string s = command({"source", "kff"});
  EXPECT_TRUE(has(s, R"("source": "kff")")) << s;
  EXPECT_TRUE(has(s, R"("source_in_use": "kff")")) << s;

  s = command({"disable"});
  EXPECT_TRUE(has(s, R"("enabled": false)")) << s;
  EXPECT_TRUE(has(s, R"("stabilizing": false)")) << s;
  EXPECT_TRUE(has(s, R"("commands_deg_s": [0.000, 0.000, 0.000, 0.000, 0.000, 0.000])")) << s;
  EXPECT_TRUE(has(s, R"("request": "disable")")) << s;

  s = command({"source", "ifb"});  // while disabled: taken, used once enabled
  EXPECT_TRUE(has(s, R"("source": "ifb")")) << s;
  EXPECT_TRUE(has(s, R"("enabled": false)")) << s;

  s = command({"enable"});
  EXPECT_TRUE(has(s, R"("enabled": true)")) << s;
  // The boards' enable sequence again, then stabilizing with iFB (the bias is calibrated).
  s = status_until(R"("stabilizing": true)", 10.0);
  EXPECT_TRUE(has(s, R"("stabilizing": true)")) << s;
  EXPECT_TRUE(has(s, R"("source_in_use": "ifb")")) << s;

  s = command({"hold"});
  EXPECT_TRUE(has(s, R"("request": "hold")")) << s;

  EXPECT_TRUE(has(ctl({socket_, "status"}).out, R"("depth_m": null)"));
  s = command({"depth", "0.94"});
  EXPECT_TRUE(has(s, R"("depth_m": 0.940)")) << s;
  EXPECT_TRUE(has(s, R"("request": "depth 0.94")")) << s;
  s = command({"depth", "fixation_point"});
  EXPECT_TRUE(has(s, R"("depth_m": null)")) << s;

  EXPECT_EQ(daemon_->stop(), 0);
  EXPECT_FALSE(fs::exists(socket_)) << "the socket file is removed at exit";
  const std::string out = daemon_output();
  EXPECT_NE(out.find("disabled (control command"), std::string::npos) << out;
  EXPECT_NE(out.find("stabilizing (ifb)"), std::string::npos) << out;
}

TEST_F(ControlSocket, HostileLinesGetErrorLinesAndTheDaemonCarriesOn) {
  ASSERT_TRUE(has(status_until(R"("cycle")", 30.0), R"("cycle")")) << daemon_output();
  const auto stream = hal::connect_unix(socket_);
  const std::string lines = std::string(5000, 'x') + "\n" + std::string("\0\x01\x02\xff", 4) + "\n\n" +
                            "frobnicate\nsource kalman\nstatus now\nlog start\nstatus\n";
  ASSERT_TRUE(stream.write_all(lines, 2000));
  std::string replies;
  std::array<char, 4096> buffer{};
  while (std::count(replies.begin(), replies.end(), '\n') < 8 && stream.wait_readable(5000)) {
    const auto n = stream.read(buffer);
    if (n <= 0) break;
    replies.append(buffer.data(), static_cast<std::size_t>(n));
  }
  std::vector<std::string> got;
  for (std::size_t at = 0, end; (end = replies.find('\n', at)) != std::string::npos; at = end + 1) {
    got.push_back(replies.substr(at, end - at));
  }
  ASSERT_EQ(got.size(), 8u) << replies;
  EXPECT_NE(got[0].find("error line too long"), std::string::npos) << got[0];
  EXPECT_NE(got[1].find("error not a text line"), std::string::npos) << got[1];
  EXPECT_NE(got[2].find("error empty request"), std::string::npos) << got[2];
  EXPECT_NE(got[3].find("error unknown request \"frobnicate\""), std::string::npos) << got[3];
  EXPECT_NE(got[4].find("error source: unknown source"), std::string::npos) << got[4];
  EXPECT_NE(got[5].find("error status: takes no arguments"), std::string::npos) << got[5];
  EXPECT_NE(got[6].find("error log start"), std::string::npos) << got[6];
  EXPECT_EQ(got[7].rfind("ok {", 0), 0u) << got[7];
  EXPECT_TRUE(daemon_->running());
}

TEST_F(ControlSocket, TheClientsExitCodesAndTheTimingLog) {
  ASSERT_TRUE(has(status_until(R"("cycle")", 30.0), R"("cycle")")) << daemon_output();
  EXPECT_EQ(ctl({socket_, "frobnicate"}).status, 2);       // refused before it is sent
  EXPECT_EQ(ctl({socket_, "source", "kalman"}).status, 2);
  EXPECT_EQ(ctl({socket_}).status, 2);                     // no request
  EXPECT_EQ(ctl({(dir_ / "none.sock").string(), "status"}).status, 1);  // no daemon there

  const std::string log = (dir_ / "timing.csv").string();
  EXPECT_EQ(ctl({socket_, "log", "stop"}).status, 1);  // none open: the daemon's error
  const auto missing = ctl({socket_, "log", "start", (dir_ / "no" / "dir.csv").string()});
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(ctl({socket_, "log", "start", log}).status, 0);
  EXPECT_TRUE(has(ctl({socket_, "status"}).out, "\"log\": \"" + log + "\""));
  EXPECT_EQ(ctl({socket_, "log", "start", log}).status, 1);  // one at a time
  status_until(R"("never")", 0.5);  // some cycles into the log
  EXPECT_EQ(ctl({socket_, "log", "stop", log}).status, 0);
  std::ifstream in(log);
  std::string anchor, header, row;
  ASSERT_TRUE(std::getline(in, anchor));
  EXPECT_EQ(anchor.rfind("# gazestab timing log: anchor realtime ", 0), 0u) << anchor;
  ASSERT_TRUE(std::getline(in, header));
  EXPECT_EQ(header.rfind("cycle,t_s,", 0), 0u);
  EXPECT_TRUE(std::getline(in, row));
  EXPECT_TRUE(daemon_->running());
}

}  // namespace
}  // namespace gazestab::test
