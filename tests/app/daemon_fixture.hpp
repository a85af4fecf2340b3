// The daemon end to end on vcan0, shared by the vcan tests (daemon_vcan_test.cpp) and the fault
// injection tests (daemon_faults_test.cpp): `gazestab run` against gazestab-boards on vcan0 and
// gazestab-mtx on a pty, the test process acting as the torso host and reading the bus
// (tools/faults/bus_view.hpp). Without vcan0 these tests FAIL (the bus socket is asserted),
// they never skip.
#pragma once

#include <gtest/gtest.h>

#include <signal.h>
#include <stdlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "bus_view.hpp"
#include "common/child_process.hpp"
#include "common/vcan_path.hpp"
#include "config/robot_loader.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "settings_text.hpp"

namespace gazestab::test {

namespace fs = std::filesystem;

inline constexpr double kDeg = 0.017453292519943295;
inline const std::string kSourceDir = GAZESTAB_SOURCE_DIR;
inline const std::string kRobotFile = kSourceDir + "/config/robots/icub-v2.toml";
inline constexpr std::size_t kNeckYaw = 2;  // head index

inline const RobotDescription& robot() {
  static const RobotDescription r = load_robot_description(kRobotFile);
  return r;
}
inline const JointMap& joint_map() {
  static const JointMap m(robot());
  return m;
}

inline std::string read_file(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Lines of `text` that contain `words`.
inline int count_lines(const std::string& text, const std::string& words) {
  int n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) n += line.find(words) != std::string::npos ? 1 : 0;
  return n;
}

/// "cycles 300, overruns (missed periods) 2" from the daemon's final summary.
inline std::optional<std::array<long, 2>> final_cycles(const std::string& out) {
  const auto at = out.find("gazestab: stopped");
  if (at == std::string::npos) return std::nullopt;
  const auto cycles = out.find("cycles ", at);
  std::array<long, 2> v{};
  if (cycles == std::string::npos ||
      std::sscanf(out.c_str() + cycles, "cycles %ld, overruns (missed periods) %ld", &v[0], &v[1]) != 2) {
    return std::nullopt;
  }
  return v;
}

/// The number after `label` in the daemon's final counters lines ("safe cycles 12"), from the
/// "gazestab: stopped" line on.
inline std::optional<long> final_counter(const std::string& out, const std::string& label) {
  const auto at = out.find("gazestab: stopped");
  if (at == std::string::npos) return std::nullopt;
  const auto field = out.find(label + " ", at);
  long v = 0;
  if (field == std::string::npos || std::sscanf(out.c_str() + field + label.size(), " %ld", &v) != 1) {
    return std::nullopt;
  }
  return v;
}

// Margins for the path tools/vcan.sh took (tests/common/vcan_path.hpp): the encoder and IMU
// timeouts the daemon runs with, how late after them the commands may turn zero, and how many
// zero commands must follow in the second after that.
inline const int kSensorTimeoutMs = vcan_ms(200);
inline const double kLateZeroS = 1.0 * vcan_slowdown();
inline const double kMinZeroCommands = 50.0 / vcan_slowdown();

using faults::HeadCmd;
using faults::Override;
using faults::Rx;
using faults::Span;
using faults::monotonic_s;
using faults::toml_string;

class DaemonFixture : public ::testing::Test {
 protected:
  explicit DaemonFixture(std::span<const hal::CanFilter> filters = faults::kCommandsAndBoard2)
      : filters_(filters) {}

  void SetUp() override {
    ::signal(SIGPIPE, SIG_IGN);
    std::string error;
    ASSERT_TRUE(bus_.open("vcan0", filters_, error))
        << "no vcan0 (" << error << "): run through tools/vcan.sh ctest --test-dir <build> -L '^(vcan|faults)$'";
    // tmpfs when there is one (the guest's /dev/shm): the CSV log on hostfs is slow.
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    std::string pattern = (base / "gazestab-daemon-test-XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    daemon_.reset();
    mtx_.reset();
    boards_.reset();
    if (HasFailure()) {
      std::printf("[ files ] kept %s\n", dir_.c_str());
      for (const char* f : {"daemon.out", "daemon.err", "boards.err", "mtx.err"}) {
        std::printf("---- %s ----\n%s", f, read_file(dir_ / f).c_str());
      }
    } else if (!dir_.empty()) {
      fs::remove_all(dir_);
    }
  }

  /// gazestab-boards with `args`, waited for until its first POSITION broadcast.
  void start_boards(const std::vector<std::string>& args = {}) {
    std::vector<std::string> argv{GAZESTAB_BOARDS_EXE, "--robot", kRobotFile, "--iface", "vcan0"};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::size_t from = bus_.log().size();
    boards_ = std::make_unique<ChildProcess>(argv, ChildIo{"", (dir_ / "boards.err").string(), false, false});
    ASSERT_TRUE(boards_->started());
    ASSERT_TRUE(bus_.wait_ms(vcan_ms(10000), [&] {
      return std::any_of(bus_.log().begin() + static_cast<std::ptrdiff_t>(from), bus_.log().end(),
                         [](const Rx& r) { return icub_can::decode_position(r.f).has_value(); });
    })) << "no POSITION broadcast from gazestab-boards";
  }

  /// gazestab-mtx with `args`; its pty path is read from the first stdout line.
  void start_mtx(const std::vector<std::string>& args, bool stdin_pipe = false) {
    std::vector<std::string> argv{GAZESTAB_MTX_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    mtx_ = std::make_unique<ChildProcess>(argv, ChildIo{"", (dir_ / "mtx.err").string(), stdin_pipe, true});
    ASSERT_TRUE(mtx_->started());
    ASSERT_TRUE(mtx_->read_line(pty_, 10000)) << "gazestab-mtx printed no pty path";
    ASSERT_EQ(pty_.rfind("/dev/", 0), 0U) << pty_;
  }

  /// config/gazestab.toml with the robot's absolute path, vcan0, the pty, an ordinary thread on
  /// any CPU, the log in the temp dir, the position hold off (a clean kFF comparison), and
  /// `extra`. Every override must replace an existing key (keeps the file in step with the
  /// documented one); the result must pass `gazestab check-config`.
  void write_settings(const std::vector<Override>& extra) {
    std::vector<Override> overrides{
        {"", "robot", toml_string(kRobotFile)},
        {"", "transport", "\"hardware\""},
        {"loop", "rate_hz", "100.0"},
        {"loop", "command_divider", "1"},
        {"loop", "priority", "0"},
        {"loop", "cpu", "-1"},
        {"loop", "lock_memory", "false"},
        {"can", "iface", "\"vcan0\""},
        {"imu", "port", toml_string(pty_)},
        {"stabilization", "position_gain", "0.0"},
        // The guest starves every process for tens of ms: the robot's 30 ms / 40 ms would flap.
        {"can", "encoder_timeout_ms", std::to_string(kSensorTimeoutMs)},
        {"imu", "timeout_ms", std::to_string(kSensorTimeoutMs)},
        {"log", "file", toml_string((dir_ / "timing.csv").string())},
        {"control", "socket", toml_string((dir_ / "ctl.sock").string())},
    };
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    const std::string base = read_file(kSourceDir + "/config/gazestab.toml");
    ASSERT_FALSE(base.empty()) << "config/gazestab.toml";
    std::vector<std::string> missing;
    const std::string out = faults::override_settings(base, overrides, "daemon test", missing);
    for (const auto& key : missing) ADD_FAILURE() << "config/gazestab.toml has no key " << key;
    ASSERT_TRUE(missing.empty());
    settings_ = dir_ / "gazestab.toml";
    std::ofstream(settings_) << out;
    ChildProcess check({GAZESTAB_DAEMON_EXE, "check-config", settings_.string()},
                       ChildIo{(dir_ / "check.out").string(), (dir_ / "check.err").string(), false, false});
    ASSERT_EQ(check.wait_exit(30000), 0) << read_file(dir_ / "check.err") << "\n" << out;
  }

  void start_daemon(double duration_s) {
    daemon_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{GAZESTAB_DAEMON_EXE, "run", "--config", settings_.string(), "--duration",
                                 std::to_string(duration_s)},
        ChildIo{(dir_ / "daemon.out").string(), (dir_ / "daemon.err").string(), false, false});
    ASSERT_TRUE(daemon_->started());
  }

  std::string daemon_output() const { return read_file(dir_ / "daemon.out"); }
  bool output_has(const std::string& text) const { return daemon_output().find(text) != std::string::npos; }

  /// Drains the bus until the daemon printed `text` (or it exited, or `timeout_ms` scaled for the path).
  void wait_for_output(const std::string& text, int timeout_ms) {
    timeout_ms = vcan_ms(timeout_ms);
    const bool seen = bus_.wait_ms(timeout_ms, [&] { return output_has(text) || !daemon_->running(); });
    ASSERT_TRUE(seen && output_has(text)) << "the daemon did not print \"" << text << "\" within " << timeout_ms
                                          << " ms" << (daemon_->running() ? "" : " (it exited)");
  }

  /// The torso host (tools/faults/bus_view.hpp host_loop) on torso yaw.
  Span host(std::optional<double> deg_s, double seconds, const std::function<bool()>& done = {}) {
    return faults::host_loop(bus_, robot().joint(Joint::torso_yaw).can, faults::constant(deg_s), seconds, done);
  }
  std::vector<HeadCmd> head_commands(std::size_t from = 0) const { return bus_.head_commands(joint_map(), from); }

  /// The torso host puts torso yaw in velocity mode and confirms it with GET_CONTROL_MODE.
  void torso_yaw_to_velocity_mode() {
    using icub_can::ControlMode;
    const auto at = joint_map().address_of(Joint::torso_yaw);
    constexpr int kAttempts = 10;
    for (int attempt = 0; attempt < kAttempts; ++attempt) {
      ASSERT_EQ(bus_.send(icub_can::encode_set_control_mode(at, ControlMode::velocity)), hal::IoResult::ok);
      bus_.wait_ms(20);
      const std::size_t from = bus_.log().size();
      ASSERT_EQ(bus_.send(icub_can::encode_get_control_mode(at)), hal::IoResult::ok);
      std::optional<std::uint8_t> mode;
      bus_.wait_ms(1000, [&] {
        for (std::size_t i = from; i < bus_.log().size(); ++i) {
          const auto& f = bus_.log()[i].f;
          if (f.id == (std::uint32_t{at.address} << 4) && f.dlc == 3 && f.data[0] == 7) mode = f.data[1];
        }
        return mode.has_value();
      });
      if (mode == static_cast<std::uint8_t>(ControlMode::velocity)) return;
      // No reply, or not in velocity: a starved board emulator's socket overflows and loses
      // frames. Ask again.
    }
    FAIL() << "the torso yaw board did not confirm velocity mode (GET_CONTROL_MODE, " << kAttempts << " attempts)";
  }

  /// SIGTERM (or the duration, or another stop signal) ended the daemon: the last frames to every
  /// head joint are VELOCITY_MOVE 0 then SET_CONTROL_MODE position; the timing summary was printed.
  void check_safe_stop() {
    bus_.wait_ms(500);
    const auto cmds = head_commands();
    for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
      const HeadCmd* last = nullptr;
      const HeadCmd* last_velocity = nullptr;
      for (const auto& c : cmds) {
        if (c.joint != j) continue;
        last = &c;
        if (c.velocity) last_velocity = &c;
      }
      const auto joint = name(faults::head_joint_at(j));
      ASSERT_NE(last, nullptr) << joint;
      EXPECT_FALSE(last->velocity) << joint << ": the last frame is a VELOCITY_MOVE " << last->deg_s;
      EXPECT_EQ(last->mode, static_cast<std::uint8_t>(icub_can::ControlMode::position)) << joint;
      ASSERT_NE(last_velocity, nullptr) << joint;
      EXPECT_EQ(last_velocity->deg_s, 0.0) << joint << ": the last VELOCITY_MOVE is not zero";
    }
    const std::string out = daemon_output();
    for (const char* words : {"gazestab: stopped", "cycles ", "overruns", "wake-up latency", "compute time"}) {
      EXPECT_NE(out.find(words), std::string::npos) << "no \"" << words << "\" in the daemon's output";
    }
    const auto summary = out.find("gazestab: stopped");
    if (summary != std::string::npos) std::printf("[ summary ] %s", out.substr(summary).c_str());
  }

  std::span<const hal::CanFilter> filters_;
  faults::BusView bus_;
  fs::path dir_;
  fs::path settings_;
  std::string pty_;
  std::unique_ptr<ChildProcess> boards_;
  std::unique_ptr<ChildProcess> mtx_;
  std::unique_ptr<ChildProcess> daemon_;
};

}  // namespace gazestab::test
