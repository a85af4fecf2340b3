// The daemon end to end: `gazestab run` against gazestab-boards on vcan0 and
// gazestab-mtx on a pty, this process acting as the torso host (VELOCITY_MOVE to torso yaw at
// 100 Hz) and reading the bus with hal::CanSocket. Label vcan: run where vcan0 exists,
//   tools/vcan.sh ctest --test-dir <build> -L "^vcan$" -R Daemon --output-on-failure
// Without vcan0 these tests FAIL (the bus socket is asserted), they never skip.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/child_process.hpp"
#include "common/vcan_path.hpp"
#include "can/can_socket.hpp"
#include "estimation/kff.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "kinematics/head_kinematics.hpp"
#include "stabilization/laws.hpp"
#include "config/robot_loader.hpp"

extern char** environ;

namespace gazestab {
namespace {

namespace fs = std::filesystem;
using icub_can::Cmd;
using icub_can::ControlMode;

constexpr double kDeg = 0.017453292519943295;
const std::string kSourceDir = GAZESTAB_SOURCE_DIR;
const std::string kRobotFile = kSourceDir + "/config/robots/icub-v2.toml";
constexpr Joint kHeadJoints[kNumHeadJoints] = {Joint::neck_pitch, Joint::neck_roll,    Joint::neck_yaw,
                                               Joint::eyes_tilt,  Joint::eyes_version, Joint::eyes_vergence};
constexpr std::size_t kNeckYaw = 2;  // index into kHeadJoints

const RobotDescription& robot() {
  static const RobotDescription r = load_robot_description(kRobotFile);
  return r;
}
const JointMap& joint_map() {
  static const JointMap m(robot());
  return m;
}

std::int64_t now_ns(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}
/// CLOCK_MONOTONIC seconds: the clock of CanFrame::rx_time_ns.
double monotonic_s() { return static_cast<double>(now_ns(CLOCK_MONOTONIC)) * 1e-9; }

std::string read_file(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- child processes ---------------------------------------------------------------------------

using test::ChildIo;
using test::ChildProcess;

// ---- the bus, as the torso host sees it -----------------------------------------------------------

struct Rx {
  hal::CanFrame f;
  double t;  ///< kernel receive time, CLOCK_MONOTONIC s
};

/// A head joint command of the daemon: VELOCITY_MOVE (deg/s) or SET_CONTROL_MODE (mode).
struct HeadCmd {
  double t = 0.0;
  std::size_t joint = 0;  ///< index into kHeadJoints
  bool velocity = false;
  double deg_s = 0.0;
  std::uint8_t mode = 0;
};

std::optional<HeadCmd> head_command(const Rx& r) {
  const auto p = icub_can::decode_polling(r.f);
  if (!p || p->dest < 1 || p->dest > 3) return std::nullopt;  // head boards: addresses 1..3
  const auto joint = joint_map().joint_at(p->target());
  if (!joint) return std::nullopt;
  HeadCmd c;
  c.t = r.t;
  c.joint = static_cast<std::size_t>(index(*joint) - kNumTorsoJoints);
  if (p->is(Cmd::VELOCITY_MOVE) && p->nargs == 4) {
    c.velocity = true;
    c.deg_s = icub_can::velocity_from_can(p->i16(0), joint_map().can(*joint));
    return c;
  }
  if (p->is(Cmd::SET_CONTROL_MODE) && p->nargs == 1) {
    c.mode = p->u8(0);
    return c;
  }
  return std::nullopt;
}

class Bus {
 public:
  bool open(std::string& error) {
    if (!socket_.open("vcan0")) {
      error = socket_.error();
      return false;
    }
    // Room for seconds of broadcasts (~1.5 kframes/s) while this process is descheduled.
    const int size = 8 << 20;
    if (::setsockopt(socket_.fd(), SOL_SOCKET, SO_RCVBUFFORCE, &size, sizeof size) != 0) {
      ::setsockopt(socket_.fd(), SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
    }
    // Only what the checks read: class 0 (the daemon's commands, the boards' replies) and the
    // class-1 broadcasts of board 2 (aliveness): every frame received costs the slow guest.
    const std::array<hal::CanFilter, 2> filters{hal::CanFilter{0x000, 0x700}, hal::CanFilter{0x120, 0x7F0}};
    if (!socket_.set_filters(filters)) {
      error = socket_.error();
      return false;
    }
    log_.reserve(200'000);
    return true;
  }
  hal::IoResult send(const hal::CanFrame& f) { return socket_.send(f); }
  void drain() {
    hal::CanFrame f;
    while (socket_.receive(f) == hal::IoResult::ok) log_.push_back({f, static_cast<double>(f.rx_time_ns) * 1e-9});
  }
  /// Drains for `ms`, or until `done()`.
  bool wait_ms(int ms, const std::function<bool()>& done = {}) {
    const std::int64_t end = now_ns(CLOCK_MONOTONIC) + std::int64_t{ms} * 1'000'000;
    while (now_ns(CLOCK_MONOTONIC) < end) {
      drain();
      if (done && done()) return true;
      pollfd p{socket_.fd(), POLLIN, 0};
      ::poll(&p, 1, 20);
    }
    drain();
    return false;
  }
  const std::vector<Rx>& log() const { return log_; }
  std::vector<HeadCmd> head_commands() const {
    std::vector<HeadCmd> out;
    for (const auto& r : log_) {
      if (const auto c = head_command(r)) out.push_back(*c);
    }
    return out;
  }
  std::uint64_t rx_dropped() const { return socket_.status().rx_dropped; }

 private:
  hal::CanSocket socket_;
  std::vector<Rx> log_;
};

struct Span {
  double begin = 0.0;  ///< monotonic s of the first / last torso command of a stream
  double end = 0.0;
};

/// The torso host: every 10 ms (absolute deadlines) VELOCITY_MOVE(torso yaw, `deg_s`) if set,
/// draining the bus, for `seconds` or until `done()` (checked every 100 ms).
Span host_loop(Bus& bus, std::optional<double> deg_s, double seconds, const std::function<bool()>& done = {}) {
  const auto move = icub_can::velocity_move(robot().joint(Joint::torso_yaw).can, deg_s.value_or(0.0), 1e6);
  Span span{monotonic_s(), monotonic_s()};
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const auto ticks = static_cast<int>(std::lround(seconds * 100.0));
  for (int i = 0; i < ticks; ++i) {
    if (deg_s) {
      bus.send(move);
      span.end = monotonic_s();
    }
    next.tv_nsec += 10'000'000;
    if (next.tv_nsec >= 1'000'000'000) next.tv_nsec -= 1'000'000'000, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    bus.drain();
    if (done && i % 10 == 9 && done()) break;
  }
  if (!deg_s) span.end = monotonic_s();
  return span;
}

struct JointStats {
  int n = 0;
  double mean = 0.0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
};

/// VELOCITY_MOVE statistics per head joint over receive times [a, b].
std::array<JointStats, kNumHeadJoints> stats(const std::vector<HeadCmd>& cmds, double a, double b) {
  std::array<JointStats, kNumHeadJoints> s{};
  for (const auto& c : cmds) {
    if (!c.velocity || c.t < a || c.t > b) continue;
    auto& j = s[c.joint];
    ++j.n;
    j.mean += c.deg_s;
    j.min = std::min(j.min, c.deg_s);
    j.max = std::max(j.max, c.deg_s);
  }
  for (auto& j : s) {
    if (j.n > 0) j.mean /= j.n;
  }
  return s;
}

std::string describe(const std::array<JointStats, kNumHeadJoints>& s, double seconds) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-13s %4d frames (%5.1f /s)  mean %7.3f  min %7.3f  max %7.3f deg/s\n",
                  std::string(name(kHeadJoints[i])).c_str(), s[i].n, s[i].n / seconds, s[i].mean, s[i].min,
                  s[i].max);
    out += line;
  }
  return out;
}

/// The daemon's kFF command for a torso yaw velocity at the boards' home pose (every joint 0,
/// vergence clamped to the controller's 1 deg), from the library: kFF x_fp_dot = J_TN[:, torso]
/// q_T_dot, then the decoupled law (neck cancels w, eyes cancel v + J_Nv q_N_dot). deg/s.
std::array<double, kNumHeadJoints> expected_kff_command(double torso_yaw_deg_s) {
  kin::JointVector q = kin::JointVector::Zero();
  q(index(Joint::eyes_vergence)) = 1.0 * kDeg;
  kin::HeadKinematicsData data;
  EXPECT_EQ(kin::compute(robot(), q, data), kin::KinStatus::ok);
  est::FixationVelocity x_fp_dot;
  est::kff_velocity(data, Eigen::Vector3d(torso_yaw_deg_s * kDeg, 0.0, 0.0), x_fp_dot);
  Eigen::Vector3d q_N_dot, q_E_dot;
  stab::DlsParams dls;
  dls.sigma_threshold = 0.02;
  dls.lambda_max = 0.02;
  stab::decoupled_law(data, x_fp_dot, dls, q_N_dot, q_E_dot);
  return {q_N_dot(0) / kDeg, q_N_dot(1) / kDeg, q_N_dot(2) / kDeg,
          q_E_dot(0) / kDeg, q_E_dot(1) / kDeg, q_E_dot(2) / kDeg};
}

/// The sign a neck-yaw velocity must have to cancel a positive torso yaw, from the joint axes
/// alone (forward kinematics at the home pose, not the law): torso yaw turns the head about its
/// axis z_T, neck yaw about z_N; cancelling needs q_N_dot z_N = -q_T_dot z_T.
double neck_yaw_sign_for_positive_torso_yaw() {
  kin::JointVector q = kin::JointVector::Zero();
  q(index(Joint::eyes_vergence)) = 1.0 * kDeg;
  kin::HeadKinematicsData data;
  kin::compute(robot(), q, data);
  // Chain order: torso pitch, roll, yaw, neck pitch, roll, yaw; link k turns about z of oMi[k-1].
  const Eigen::Vector3d z_T = data.oMi[2].block<3, 1>(0, 2);
  const Eigen::Vector3d z_N = data.oMi[5].block<3, 1>(0, 2);
  std::printf("[ axes   ] home pose, root frame: torso yaw axis (%.3f %.3f %.3f), neck yaw axis (%.3f %.3f %.3f)\n",
              z_T(0), z_T(1), z_T(2), z_N(0), z_N(1), z_N(2));
  EXPECT_GT(std::fabs(z_T.dot(z_N)), 0.99) << "torso yaw and neck yaw axes not parallel at home";
  return z_T.dot(z_N) > 0 ? -1.0 : 1.0;
}

/// "cycles 300, overruns (missed periods) 2" from the daemon's final summary.
std::optional<std::array<long, 2>> final_cycles(const std::string& out) {
  const auto at = out.find("gazestab: stopped");
  if (at == std::string::npos) return std::nullopt;
  const auto cycles = out.find("cycles ", at);
  std::array<long, 2> v{};
  if (cycles == std::string::npos ||
      std::sscanf(out.c_str() + cycles, "cycles %ld, overruns (missed periods) %ld", &v[0],
                  &v[1]) != 2) {
    return std::nullopt;
  }
  return v;
}

// Margins for the path tools/vcan.sh took (tests/common/vcan_path.hpp): the encoder and IMU
// timeouts the daemon runs with, how late after them the commands may turn zero, and how many
// zero commands must follow in the second after that.
const int kSensorTimeoutMs = test::vcan_ms(200);
const double kLateZeroS = 1.0 * test::vcan_slowdown();
const double kMinZeroCommands = 50.0 / test::vcan_slowdown();

// ---- the fixture: boards, MTx, settings, daemon ----------------------------------------------------

/// A TOML string (GCC 12 warns falsely, -Wrestrict, on "\"" + s + "\"").
std::string toml_string(const std::string& s) {
  std::string q(1, '"');
  q.append(s).push_back('"');
  return q;
}

struct Override {
  std::string section;
  std::string key;
  std::string value;  ///< TOML, quotes included for strings
};

class DaemonVcan : public ::testing::Test {
 protected:
  void SetUp() override {
    ::signal(SIGPIPE, SIG_IGN);
    std::string error;
    ASSERT_TRUE(bus_.open(error)) << "no vcan0 (" << error
                                  << "): run through tools/vcan.sh ctest --test-dir <build> -L '^vcan$'";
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
      for (const char* f : {"daemon.out", "daemon.err"}) {
        std::printf("---- %s ----\n%s", f, read_file(dir_ / f).c_str());
      }
    } else if (!dir_.empty()) {
      fs::remove_all(dir_);
    }
  }

  void start_boards() {
    boards_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{GAZESTAB_BOARDS_EXE, "--robot", kRobotFile, "--iface", "vcan0"},
        ChildIo{"", (dir_ / "boards.err").string(), false, false});
    ASSERT_TRUE(boards_->started());
    ASSERT_TRUE(bus_.wait_ms(10000, [&] {
      return std::any_of(bus_.log().begin(), bus_.log().end(),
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
    };
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    std::vector<bool> used(overrides.size(), false);
    std::ifstream in(kSourceDir + "/config/gazestab.toml");
    ASSERT_TRUE(in) << "config/gazestab.toml";
    std::string out, section;
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] == '[') {
        section = line.substr(1, line.find(']') - 1);
      } else if (const auto eq = line.find('='); !line.empty() && line[0] != '#' && eq != std::string::npos) {
        std::string key = line.substr(0, eq);
        key.erase(key.find_last_not_of(' ') + 1);
        for (std::size_t i = 0; i < overrides.size(); ++i) {
          if (overrides[i].section == section && overrides[i].key == key) {
            line = key + " = " + overrides[i].value + "  # daemon_vcan_test";
            used[i] = true;
          }
        }
      }
      out += line + "\n";
    }
    for (std::size_t i = 0; i < overrides.size(); ++i) {
      ASSERT_TRUE(used[i]) << "config/gazestab.toml has no key " << overrides[i].section << "." << overrides[i].key;
    }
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
    timeout_ms = test::vcan_ms(timeout_ms);
    const bool seen = bus_.wait_ms(timeout_ms, [&] { return output_has(text) || !daemon_->running(); });
    ASSERT_TRUE(seen && output_has(text)) << "the daemon did not print \"" << text << "\" within " << timeout_ms
                                          << " ms" << (daemon_->running() ? "" : " (it exited)");
  }

  /// The torso host puts torso yaw in velocity mode and confirms it with GET_CONTROL_MODE.
  void torso_yaw_to_velocity_mode() {
    const auto at = joint_map().address_of(Joint::torso_yaw);
    ASSERT_EQ(bus_.send(icub_can::encode_set_control_mode(at, ControlMode::velocity)), hal::IoResult::ok);
    bus_.wait_ms(20);
    for (int attempt = 0; attempt < 5; ++attempt) {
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
      if (mode) {
        ASSERT_EQ(*mode, static_cast<std::uint8_t>(ControlMode::velocity)) << "torso yaw not in velocity mode";
        return;
      }
    }
    FAIL() << "no GET_CONTROL_MODE reply from the torso yaw board";
  }

  /// SIGTERM (or the duration) ended the daemon: exit 0; the last frames to every head joint are
  /// VELOCITY_MOVE 0 then SET_CONTROL_MODE position; the timing summary was printed.
  void check_safe_stop() {
    bus_.wait_ms(500);
    const auto cmds = bus_.head_commands();
    for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
      const HeadCmd* last = nullptr;
      const HeadCmd* last_velocity = nullptr;
      for (const auto& c : cmds) {
        if (c.joint != j) continue;
        last = &c;
        if (c.velocity) last_velocity = &c;
      }
      const auto joint = name(kHeadJoints[j]);
      ASSERT_NE(last, nullptr) << joint;
      EXPECT_FALSE(last->velocity) << joint << ": the last frame is a VELOCITY_MOVE " << last->deg_s;
      EXPECT_EQ(last->mode, static_cast<std::uint8_t>(ControlMode::position)) << joint;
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

  Bus bus_;
  fs::path dir_;
  fs::path settings_;
  std::string pty_;
  std::unique_ptr<ChildProcess> boards_;
  std::unique_ptr<ChildProcess> mtx_;
  std::unique_ptr<ChildProcess> daemon_;
};

TEST_F(DaemonVcan, KffNeckCancelsTorsoYawAtTheCommandRateAndStopsSafely) {
  start_boards();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0"}));
  // The board mock's joints follow their commands at once, unlike a neck: the adaptation would
  // fit that plant and the eyes would take its modelled translation, not the library's law here.
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"kff\""},
                                          {"estimation", "torso_velocity", "\"commanded\""},
                                          {"estimation", "model_adaptation", "false"},
                                          {"estimation", "model_latency_adaptation", "false"}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(55.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (kff)", 30000));
  EXPECT_TRUE(output_has("gazestab: running"));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());

  const double v_torso = 10.0;
  const Span quiet = host_loop(bus_, std::nullopt, 1.0);
  const Span moving = host_loop(bus_, v_torso, 3.0);
  const Span after = host_loop(bus_, std::nullopt, 1.0);
  const int sigterm_status = daemon_->stop();
  ASSERT_EQ(sigterm_status, 0) << "gazestab did not exit cleanly on SIGTERM";
  bus_.wait_ms(500);  // the last cycles and the safe stop may still sit in this socket

  const auto cmds = bus_.head_commands();
  const double window = moving.end - (moving.begin + 0.5);
  const auto still = stats(cmds, quiet.begin + 0.2, quiet.end);
  const auto move = stats(cmds, moving.begin + 0.5, moving.end);
  const auto rest = stats(cmds, after.begin + 0.5, after.end);
  const auto expected = expected_kff_command(v_torso);
  std::printf("[ still  ] before the torso moves:\n%s", describe(still, quiet.end - quiet.begin - 0.2).c_str());
  std::printf("[ moving ] torso yaw %+.1f deg/s, from 0.5 s after the first torso command:\n%s", v_torso,
              describe(move, window).c_str());
  std::printf("[ expect ] library kFF + decoupled law at the home pose: neck (%.3f %.3f %.3f) eyes (%.3f %.3f %.3f)\n",
              expected[0], expected[1], expected[2], expected[3], expected[4], expected[5]);
  std::printf("[ rest   ] torso commands stopped (0.5 s on):\n%s", describe(rest, after.end - after.begin - 0.5).c_str());
  std::printf("[ bus    ] %zu frames received, %llu dropped by the socket\n", bus_.log().size(),
              static_cast<unsigned long long>(bus_.rx_dropped()));

  // Rate: one VELOCITY_MOVE per joint per cycle at 100 Hz, missed periods skipped (a loaded
  // guest runs far fewer): never above 100 /s, and exactly one per cycle the daemon counted
  // (+1: the zero of the safe stop) when this socket lost nothing.
  const auto cycles = final_cycles(daemon_output());
  ASSERT_TRUE(cycles) << "no \"cycles N, overruns (missed periods) M\" in the daemon's output";
  const auto all = stats(cmds, 0.0, 1e300);
  std::printf("[ rate   ] daemon: %ld cycles, %ld missed periods (%.0f %% of the periods ran)\n", (*cycles)[0],
              (*cycles)[1], 100.0 * static_cast<double>((*cycles)[0]) / static_cast<double>((*cycles)[0] + (*cycles)[1]));
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    const double rate = move[j].n / window;
    EXPECT_LT(rate, 105.0) << name(kHeadJoints[j]);
    EXPECT_GT(rate, 15.0 / test::vcan_slowdown()) << name(kHeadJoints[j]) << ": the guest is too loaded, or the daemon stalls";
    if (bus_.rx_dropped() == 0) {
      EXPECT_EQ(all[j].n, (*cycles)[0] + 1) << name(kHeadJoints[j]) << ": VELOCITY_MOVE frames vs daemon cycles";
    }
  }
  // Sign: a torso yaw turns the head about the vertical; the neck turns it back. In joint units
  // the sign follows from the axes (antiparallel on the iCub: the same sign as the torso).
  const double sign = neck_yaw_sign_for_positive_torso_yaw();
  std::printf("[ sign   ] neck yaw must be %s for a positive torso yaw\n", sign > 0 ? "positive" : "negative");
  EXPECT_GT(expected[kNeckYaw] * sign, 0.9 * v_torso) << "the library's law disagrees with the axes";
  EXPECT_GT(move[kNeckYaw].mean * sign, 0.0) << "neck yaw does not oppose the torso yaw";
  EXPECT_NEAR(move[kNeckYaw].mean, expected[kNeckYaw], 0.25 * v_torso) << "neck yaw magnitude (some cycles safe?)";
  const double weakest = sign > 0 ? move[kNeckYaw].min : -move[kNeckYaw].max;   // along `sign`
  const double strongest = sign > 0 ? move[kNeckYaw].max : -move[kNeckYaw].min;
  EXPECT_GE(weakest, 0.0) << "neck yaw with the wrong sign during the torso yaw";
  EXPECT_NEAR(strongest, std::fabs(expected[kNeckYaw]), 0.1) << "largest neck yaw command";
  for (std::size_t j : {std::size_t{0}, std::size_t{1}}) {
    EXPECT_NEAR(move[j].mean, expected[j], 0.1 * v_torso) << name(kHeadJoints[j]);
  }
  for (std::size_t j = 3; j < kNumHeadJoints; ++j) {
    EXPECT_NEAR(move[j].mean, expected[j], 0.5 + 0.3 * std::fabs(expected[j])) << name(kHeadJoints[j]);
    if (std::fabs(expected[j]) > 1.0) {
      EXPECT_GT(move[j].mean * expected[j], 0.0) << name(kHeadJoints[j]) << " sign";
    }
  }
  // No torso motion, no command (the position hold is off).
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(still[j].n, 0) << name(kHeadJoints[j]);
    EXPECT_NEAR(still[j].mean, 0.0, 0.3) << name(kHeadJoints[j]) << " before the torso moved";
    EXPECT_GT(rest[j].n, 0) << name(kHeadJoints[j]);
    EXPECT_NEAR(rest[j].mean, 0.0, 0.3) << name(kHeadJoints[j]) << " after the torso stopped";
  }
  check_safe_stop();
}

/// First receive time >= `from` from which every VELOCITY_MOVE to every head joint is zero
/// (nullopt if commands are still non-zero at the end, or no zero frame came).
std::optional<double> zero_from(const std::vector<HeadCmd>& cmds, double from) {
  std::optional<double> t;
  for (const auto& c : cmds) {
    if (!c.velocity || c.t < from) continue;
    if (c.deg_s != 0.0) {
      t.reset();
    } else if (!t) {
      t = c.t;
    }
  }
  return t;
}

TEST_F(DaemonVcan, SilentBoardsZeroTheCommands) {
  start_boards();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0"}));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"kff\""}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(55.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (kff)", 30000));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());

  const Span moving = host_loop(bus_, 10.0, 1.5);
  const auto before = stats(bus_.head_commands(), moving.begin + 0.5, moving.end);
  std::printf("[ moving ] before the boards go silent:\n%s", describe(before, moving.end - moving.begin - 0.5).c_str());
  ASSERT_GT(before[kNeckYaw].mean * neck_yaw_sign_for_positive_torso_yaw(), 5.0)
      << "the neck does not compensate: nothing to see stop";

  const double t_kill = monotonic_s();
  ASSERT_EQ(boards_->stop(), 0) << "gazestab-boards did not exit on SIGTERM";
  host_loop(bus_, 10.0, 1.5);  // the torso host keeps commanding
  ASSERT_NO_FATAL_FAILURE(wait_for_output("every velocity reference zero: stale encoders", 10000));

  double t_last_broadcast = 0.0;
  for (const auto& r : bus_.log()) {
    if (icub_can::decode_position(r.f)) t_last_broadcast = std::max(t_last_broadcast, r.t);
  }
  const auto cmds = bus_.head_commands();
  const auto t_zero = zero_from(cmds, t_last_broadcast);
  ASSERT_TRUE(t_zero) << "the head commands are not zero after the boards went silent";
  const auto after = stats(cmds, *t_zero, monotonic_s());
  std::printf("[ silent ] boards SIGTERM at +0, last POSITION broadcast %+.1f ms, commands all zero from %+.1f ms "
              "(%.1f ms = %.1f periods after the last broadcast; encoder timeout %d ms)\n%s",
              (t_last_broadcast - t_kill) * 1e3, (*t_zero - t_kill) * 1e3, (*t_zero - t_last_broadcast) * 1e3,
              (*t_zero - t_last_broadcast) * 100.0, kSensorTimeoutMs, describe(after, monotonic_s() - *t_zero).c_str());
  EXPECT_LT(*t_zero - t_last_broadcast, kLateZeroS)
      << "zero commands came late (encoder timeout " << kSensorTimeoutMs << " ms)";
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(after[j].n, kMinZeroCommands) << name(kHeadJoints[j]) << ": the daemon must keep sending (zero) commands";
    EXPECT_EQ(after[j].max, 0.0) << name(kHeadJoints[j]);
    EXPECT_EQ(after[j].min, 0.0) << name(kHeadJoints[j]);
  }
  ASSERT_EQ(daemon_->stop(), 0);
  check_safe_stop();
}

TEST_F(DaemonVcan, SilentImuMakesFusedFallBackToKff) {
  start_boards();
  // Silent (no bytes, the pty stays open) 10 s after GoToMeasurement: after calibration.
  const std::string silent_after_s = std::to_string(test::vcan_ms(10000) / 1000);
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro", "0", "0", "0", "--stop-after", silent_after_s}));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"fused\""},
                                          {"estimation", "imu_fallback", "\"kff\""},
                                          {"estimation", "bias_samples", "100"}}));
  ASSERT_NO_FATAL_FAILURE(start_daemon(55.0));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (fused)", 30000));
  EXPECT_TRUE(output_has("gazestab: calibrating gyro bias"));
  ASSERT_NO_FATAL_FAILURE(torso_yaw_to_velocity_mode());

  // Torso yaw for 1.5 s with the IMU alive, then still until the MTx falls silent (the neck
  // must stay clear of its limit: 10 deg/s for long drives it into the 5 deg margin), then again.
  const std::string fallback = "gazestab: estimation source kff (configured fused): IMU stale";
  const Span fused = host_loop(bus_, 10.0, 1.5);
  host_loop(bus_, std::nullopt, 25.0 * test::vcan_slowdown(), [&] { return output_has(fallback); });
  ASSERT_TRUE(output_has(fallback)) << "no fall-back line after the MTx went silent";
  const Span kff = host_loop(bus_, 10.0, 2.0);
  ASSERT_EQ(daemon_->stop(), 0);
  bus_.wait_ms(500);

  const auto cmds = bus_.head_commands();
  const auto before = stats(cmds, fused.begin + 0.5, fused.end);
  const auto after = stats(cmds, kff.begin + 0.3, kff.end);
  const auto expected = expected_kff_command(10.0);
  std::printf("[ fused  ] torso yaw +10 deg/s, gyro 0 (a head held still, as far as the MTx says):\n%s",
              describe(before, fused.end - fused.begin - 0.5).c_str());
  std::printf("[ kff    ] after the fall-back (expected neck yaw %.3f):\n%s", expected[kNeckYaw],
              describe(after, kff.end - kff.begin - 0.3).c_str());
  EXPECT_NEAR(after[kNeckYaw].mean, expected[kNeckYaw], 1.5) << "kFF after the fall-back: neck yaw opposes the torso";
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(after[j].n / (kff.end - kff.begin - 0.3), 15.0 / test::vcan_slowdown());
  }
  check_safe_stop();
}

TEST_F(DaemonVcan, UnpluggedImuWithZeroFallbackZeroesIfbCommands) {
  start_boards();
  ASSERT_NO_FATAL_FAILURE(start_mtx({"--gyro-file", "-"}, /*stdin_pipe=*/true));
  ASSERT_TRUE(mtx_->write_stdin("0 0 0 0\n"));
  ASSERT_NO_FATAL_FAILURE(write_settings({{"estimation", "source", "\"ifb\""},
                                          {"estimation", "imu_fallback", "\"zero\""},
                                          {"estimation", "bias_samples", "100"}}));
  const double duration = 20.0;
  const double t_start = monotonic_s();
  ASSERT_NO_FATAL_FAILURE(start_daemon(duration));
  ASSERT_NO_FATAL_FAILURE(wait_for_output("gazestab: stabilizing (ifb)", 30000));

  // The MTx now reports a head rotation (0.05 rad/s about each sensor axis): iFB counters it.
  ASSERT_TRUE(mtx_->write_stdin("0 0.05 0.05 0.05\n"));
  const Span turning = host_loop(bus_, std::nullopt, 0.8);
  const auto cmds_turning = bus_.head_commands();
  const auto during = stats(cmds_turning, turning.begin + 0.3, turning.end);
  std::printf("[ ifb    ] gyro 0.05 rad/s per axis:\n%s", describe(during, turning.end - turning.begin - 0.3).c_str());
  double largest = 0.0;
  for (const auto& s : during) largest = std::max({largest, std::fabs(s.min), std::fabs(s.max)});
  ASSERT_GT(largest, 0.5) << "iFB does not command anything for a turning head";

  const double t_kill = monotonic_s();
  ASSERT_NE(mtx_->stop(), -1);  // the pty master closes: reads fail, the daemon retries once a second
  const std::string stale = "gazestab: estimation source none (configured ifb): IMU stale";
  host_loop(bus_, std::nullopt, 10.0 * test::vcan_slowdown(), [&] { return output_has(stale); });
  EXPECT_TRUE(output_has(stale)) << "no zero fall-back line after the MTx went away";
  host_loop(bus_, std::nullopt, 1.0);

  const auto cmds = bus_.head_commands();
  const auto t_zero = zero_from(cmds, t_kill);
  ASSERT_TRUE(t_zero) << "the head commands are not zero after the IMU went away";
  const auto after = stats(cmds, *t_zero, monotonic_s());
  std::printf("[ silent ] MTx killed at +0, commands all zero from %+.1f ms (IMU timeout %d ms)\n%s",
              (*t_zero - t_kill) * 1e3, kSensorTimeoutMs, describe(after, monotonic_s() - *t_zero).c_str());
  EXPECT_LT(*t_zero - t_kill, kLateZeroS) << "zero commands came late (IMU timeout " << kSensorTimeoutMs << " ms)";
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    EXPECT_GT(after[j].n, kMinZeroCommands) << name(kHeadJoints[j]);
    EXPECT_EQ(after[j].max, 0.0) << name(kHeadJoints[j]);
  }
  // This one ends by --duration, not SIGTERM.
  bus_.wait_ms(45000, [&] { return !daemon_->running(); });
  const double ran = monotonic_s() - t_start;
  EXPECT_EQ(daemon_->wait_exit(1000), 0) << "gazestab did not end after --duration";
  // --duration is time: the periods run plus the periods missed (a starved guest misses many).
  const auto cycles = final_cycles(daemon_output());
  ASSERT_TRUE(cycles);
  const long periods = (*cycles)[0] + (*cycles)[1];
  std::printf("[ duration ] --duration %.0f s: exited %.1f s after start, %ld cycles + %ld missed periods\n", duration,
              ran, (*cycles)[0], (*cycles)[1]);
  EXPECT_GE(periods, std::lround(duration * 100.0));
  EXPECT_LE(periods, std::lround(duration * 100.0) + 50) << "--duration counted only the cycles that ran";
  check_safe_stop();
}

}  // namespace
}  // namespace gazestab
