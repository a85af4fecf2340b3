// gazestab-boards on vcan0, driven from this process through hal::CanSocket and checked with
// can-utils (candump -L, cansend) as independent clients. Label vcan: run where vcan0 exists,
//   tools/vcan.sh ctest --test-dir <build> -L "^vcan$" -R BoardsVcan --output-on-failure
// Without vcan0 these tests FAIL (CanSocket::open is asserted), they never skip.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "common/child_process.hpp"
#include "common/vcan_path.hpp"
#include "can/can_socket.hpp"
#include "candump_format.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "robot/joint_map.hpp"
#include "config/robot_loader.hpp"

extern char** environ;

namespace gazestab::icub_can {
namespace {

const std::string kRobotFile = std::string(GAZESTAB_SOURCE_DIR) + "/config/robots/icub-v2.toml";

const RobotDescription& robot() {
  static const RobotDescription r = load_robot_description(kRobotFile);
  return r;
}

std::int64_t now_ns(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

using test::ChildProcess;

/// Room for a few seconds of broadcasts while the test is busy (e.g. spawning cansend).
void enlarge_receive_buffer(hal::CanSocket& bus) {
  const int size = 4 << 20;
  if (::setsockopt(bus.fd(), SOL_SOCKET, SO_RCVBUFFORCE, &size, sizeof size) != 0) {
    ::setsockopt(bus.fd(), SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
  }
}

/// Polls `file` until it contains `text` or `timeout_ms` passed.
bool file_contains(const std::filesystem::path& file, const std::string& text, int timeout_ms) {
  for (int waited = 0; waited < timeout_ms; waited += 20) {
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);) {
      if (line.find(text) != std::string::npos) return true;
    }
    ::usleep(20'000);
  }
  return false;
}

ChildProcess start_boards() { return ChildProcess({GAZESTAB_BOARDS_EXE, "--robot", kRobotFile, "--iface", "vcan0"}); }

/// Receives until `pred(frame)` or `timeout_ms`; returns the matching frame.
template <typename Pred>
std::optional<hal::CanFrame> receive_until(hal::CanSocket& bus, int timeout_ms, Pred pred) {
  const std::int64_t end = now_ns(CLOCK_MONOTONIC) + std::int64_t{timeout_ms} * 1'000'000;
  while (now_ns(CLOCK_MONOTONIC) < end) {
    hal::CanFrame f;
    while (bus.receive(f) == hal::IoResult::ok) {
      if (pred(f)) return f;
    }
    pollfd p{bus.fd(), POLLIN, 0};
    ::poll(&p, 1, 10);
  }
  return std::nullopt;
}

bool is_status_mode(const hal::CanFrame& f, AxisAddress a, ControlMode m) {
  const auto s = decode_status(f);
  return s && s->address == a.address && s->axes[a.axis].mode == static_cast<std::uint8_t>(m);
}

struct Sample {
  double t;    ///< s, kernel receive time
  double deg;  ///< from the POSITION broadcast
};

/// Least-squares slope of deg over t.
double slope(const std::vector<Sample>& s) {
  double mt = 0, md = 0;
  for (const auto& x : s) mt += x.t, md += x.deg;
  mt /= static_cast<double>(s.size());
  md /= static_cast<double>(s.size());
  double num = 0, den = 0;
  for (const auto& x : s) num += (x.t - mt) * (x.deg - md), den += (x.t - mt) * (x.t - mt);
  return num / den;
}

struct StreamRun {
  double v_cmd = 0.0;
  std::vector<Sample> samples;  ///< POSITION broadcasts of the joint's address
  std::size_t streamed = 0;     ///< samples received while streaming
  double max_send_gap_ms = 0.0;
  std::int64_t last_send_ns = 0;  ///< CLOCK_MONOTONIC, as CanFrame::rx_time_ns
  bool disturbed() const {
    return max_send_gap_ms > 60.0 * test::vcan_slowdown() ||
           static_cast<double>(streamed) < 150.0 / test::vcan_slowdown();
  }
};

/// Streams VELOCITY_MOVE(v) every 10 ms for 1 s (absolute deadlines) draining the broadcasts,
/// then watches 600 ms more without commands.
StreamRun stream_and_watch(hal::CanSocket& bus, const JointCan& c, AxisAddress at, double v) {
  StreamRun r;
  r.v_cmd = v;
  r.samples.reserve(4000);
  const hal::CanFrame move = velocity_move(c, v, 1e6);  // acceleration saturated: a step
  const auto record = [&](const hal::CanFrame& f) {
    if (const auto p = decode_position(f); p && p->address == at.address) {
      r.samples.push_back({static_cast<double>(f.rx_time_ns) * 1e-9, ticks_to_deg(p->ticks[at.axis], c)});
    }
  };
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  std::int64_t last_send_mono = 0;
  for (int i = 0; i < 100; ++i) {
    if (bus.send(move) != hal::IoResult::ok) r.max_send_gap_ms = 1e9;
    const std::int64_t mono = now_ns(CLOCK_MONOTONIC);
    if (last_send_mono != 0) r.max_send_gap_ms = std::max(r.max_send_gap_ms, static_cast<double>(mono - last_send_mono) * 1e-6);
    last_send_mono = mono;
    r.last_send_ns = now_ns(CLOCK_MONOTONIC);
    next.tv_nsec += 10'000'000;
    if (next.tv_nsec >= 1'000'000'000) next.tv_nsec -= 1'000'000'000, ++next.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    hal::CanFrame f;
    while (bus.receive(f) == hal::IoResult::ok) record(f);
  }
  r.streamed = r.samples.size();
  receive_until(bus, 600, [&](const hal::CanFrame& f) {
    record(f);
    return false;
  });
  return r;
}

TEST(BoardsVcan, VelocityStreamMovesAtCommandedSpeedAndWatchdogStops) {
  hal::CanSocket bus;
  ASSERT_TRUE(bus.open("vcan0")) << bus.error() << " (run through tools/vcan.sh)";
  enlarge_receive_buffer(bus);
  ChildProcess boards = start_boards();
  ASSERT_TRUE(boards.started());
  const JointMap map(robot());
  const Joint joint = Joint::eyes_version;
  const JointCan& c = map.can(joint);
  const AxisAddress at = map.address_of(joint);
  ASSERT_TRUE(receive_until(bus, 10000, [](const hal::CanFrame& f) { return decode_position(f).has_value(); }))
      << "no POSITION broadcast from gazestab-boards";
  ASSERT_EQ(bus.send(encode_set_control_mode(at, ControlMode::velocity)), hal::IoResult::ok);
  ASSERT_TRUE(receive_until(bus, 2000, [&](const hal::CanFrame& f) { return is_status_mode(f, at, ControlMode::velocity); }))
      << "no STATUS with velocity mode";

  // A loaded guest can starve this process or the boards for tens of ms; such a run is
  // disturbed (not a failure of the boards) and repeated, alternating direction, up to 4 times.
  StreamRun run;
  for (int attempt = 0; attempt < 4; ++attempt) {
    run = stream_and_watch(bus, c, at, attempt % 2 == 0 ? 10.0 : -10.0);
    std::printf("[ attempt %d ] %zu broadcasts while streaming, longest gap between sends %.1f ms%s\n", attempt,
                run.streamed, run.max_send_gap_ms, run.disturbed() ? " -> disturbed, again" : "");
    if (!run.disturbed()) break;
  }
  ASSERT_FALSE(run.disturbed()) << "the guest is too loaded to stream VELOCITY_MOVE every 10 ms";
  const auto& samples = run.samples;
  const double v_q = velocity_from_can(velocity_to_can(run.v_cmd, c), c);

  // Speed from the middle of the streamed window (skip the first 200 ms).
  std::vector<Sample> window;
  for (std::size_t i = 0; i < run.streamed; ++i) {
    if (samples[i].t > samples.front().t + 0.2) window.push_back(samples[i]);
  }
  ASSERT_GT(window.size(), 50U);
  const double v_meas = slope(window);
  std::printf("[ measured ] commanded %.3f deg/s (quantised %.4f), measured %.4f deg/s (error %.2f %%) "
              "by least squares over %zu broadcasts\n",
              run.v_cmd, v_q, v_meas, 100.0 * (v_meas - v_q) / v_q, window.size());
  EXPECT_NEAR(v_meas, v_q, 0.1 * std::fabs(v_q));

  // Stop: the last broadcast that differs from its predecessor marks the stop time.
  double t_stop = samples.front().t;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].deg != samples[i - 1].deg) t_stop = samples[i].t;
  }
  const double delay_ms = (t_stop - static_cast<double>(run.last_send_ns) * 1e-9) * 1e3;
  std::printf("[ measured ] stop %.1f ms after the last VELOCITY_MOVE (velocity timeout 100 ms)\n", delay_ms);
  EXPECT_GT(delay_ms, 60.0);
  EXPECT_LT(delay_ms, 400.0 * test::vcan_slowdown());  // generous: a loaded guest delays the boards process
  EXPECT_GT(samples.back().t - t_stop, 0.3) << "still moving at the end";
  EXPECT_EQ(boards.stop(), 0) << "gazestab-boards did not exit cleanly on SIGTERM";
}

TEST(BoardsVcan, CanUtilsSeeTheFramesAndCansendIsObeyed) {
  hal::CanSocket bus;
  ASSERT_TRUE(bus.open("vcan0")) << bus.error() << " (run through tools/vcan.sh)";
  enlarge_receive_buffer(bus);
  // candump writes to tmpfs when there is one: on hostfs it is slow enough to drop frames.
  const auto dir = std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm")
                                                             : std::filesystem::temp_directory_path();
  const auto log = dir / ("gazestab-boards-candump-" + std::to_string(::getpid()) + ".log");
  ChildProcess candump({"candump", "-L", "-r", "4000000", "vcan0"}, test::stdout_to(log.string()));
  ASSERT_TRUE(candump.started());
  ChildProcess boards = start_boards();
  ASSERT_TRUE(boards.started());
  ASSERT_TRUE(receive_until(bus, 10000, [](const hal::CanFrame& f) { return decode_position(f).has_value(); }));
  // candump is listening once its log has lines.
  for (int i = 0; i < 500 && std::filesystem::file_size(log) == 0; ++i) ::usleep(10'000);
  ASSERT_GT(std::filesystem::file_size(log), 0U) << "candump wrote nothing";

  // One independent cansend: eyes_tilt (address 2, axis 1) to velocity mode. Then ask the board
  // (GET_CONTROL_MODE) rather than wait for the one STATUS frame, which a slow guest may drop.
  ChildProcess cansend({"cansend", "vcan0", "002#8902"});
  ASSERT_EQ(cansend.wait(), 0);
  ASSERT_EQ(bus.send(encode_get_control_mode({2, 1})), hal::IoResult::ok);
  const auto mode_reply = receive_until(bus, 3000, [](const hal::CanFrame& f) {
    return f.id == 0x020 && f.dlc == 3 && f.data[0] == (0x80 | 7);
  });
  ASSERT_TRUE(mode_reply) << "no GET_CONTROL_MODE reply; rx_dropped " << bus.status().rx_dropped;
  EXPECT_EQ(mode_reply->data[1], static_cast<std::uint8_t>(ControlMode::velocity)) << "cansend 002#8902 not obeyed";
  // And a VELOCITY_MOVE of ours moves the joint.
  const JointCan& tilt = robot().joint(Joint::eyes_tilt).can;
  const hal::CanFrame move = velocity_move(tilt, 20.0, 1e6);
  ASSERT_EQ(bus.send(move), hal::IoResult::ok);
  EXPECT_TRUE(receive_until(bus, 1000, [&](const hal::CanFrame& f) {
    const auto p = decode_position(f);
    return p && p->address == 2 && p->ticks[1] > deg_to_ticks(0.0, tilt);
  })) << "eyes_tilt did not move";
  // candump lags in a loaded guest and drops its queue on SIGTERM: wait until it logged a
  // sentinel sent after everything we check (the boards keep broadcasting, so its stdio flushes).
  hal::CanFrame sentinel;
  ASSERT_TRUE(tools::parse_frame("7FF#5E4714E1", sentinel));
  ASSERT_EQ(bus.send(sentinel), hal::IoResult::ok);
  EXPECT_TRUE(file_contains(log, "7FF#5E4714E1", 15000)) << "candump did not log the sentinel";
  EXPECT_EQ(boards.stop(), 0);
  candump.stop();

  std::ifstream in(log);
  std::string line;
  bool saw_cansend = false, saw_ours = false;
  std::vector<int> positions(16, 0);
  std::string polling;  // the class-0 frames candump saw, for the failure message
  int lines = 0;
  while (std::getline(in, line)) {
    tools::LogLine l;
    if (!tools::parse_log_line(line, l)) continue;
    ++lines;
    if (decode_polling(l.frame)) polling.append(1, ' ').append(tools::frame_to_string(l.frame));
    EXPECT_EQ(l.iface_name(), "vcan0");
    saw_cansend |= tools::frame_to_string(l.frame) == "002#8902";
    saw_ours |= tools::frame_to_string(l.frame) == tools::frame_to_string(move);
    if (const auto p = decode_position(l.frame)) ++positions[p->address];
  }
  std::filesystem::remove(log);
  EXPECT_TRUE(saw_cansend) << "candump missed cansend's frame; " << lines << " lines, polling:" << polling;
  EXPECT_TRUE(saw_ours) << tools::frame_to_string(move) << "; polling:" << polling;
  for (int a : {1, 2, 3, 5, 6}) EXPECT_GT(positions[static_cast<std::size_t>(a)], 10) << "address " << a;
}

}  // namespace
}  // namespace gazestab::icub_can
