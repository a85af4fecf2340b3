// gazestab-boards: the robot's head and torso motor boards on a SocketCAN interface.
//
//   gazestab-boards --robot config/robots/icub-v2.toml --iface vcan0 [--home J=DEG ...]
//                   [--firmware-defaults] [--require-handshake] [--status-every S]
//                   [--reset-silence-ms MS]
//
// Every 1 ms (absolute deadlines, clock_nanosleep on CLOCK_MONOTONIC): drain the socket without
// blocking into the emulator, run one board loop, send what the boards broadcast or answer.
// Missed ticks are caught up (at most 200 per wake-up) so emulated time follows the wall clock.
// SIGINT/SIGTERM end it cleanly (exit 0). SIGUSR1 power-cycles every board (a board reset, for
// the fault tests): no frame in or out for --reset-silence-ms (default 500; the joints hold
// still), then every board back at its firmware power-on defaults whatever the flags said at
// start: idle, velocity shift 4, velocity timeout 2000 ms, the protocol handshake needed again
// (with --require-handshake), STATUS sent anew; the joint positions are kept. It prints
// "gazestab-boards: power cycle: every board silent for MS ms, then at firmware defaults" to
// stderr. Try it:
//   gazestab-boards --robot config/robots/icub-v2.toml --iface vcan0 &
//   cansend vcan0 003#0902; cansend vcan0 $(gazestab-can velocity --robot ... eyes_version 10 --accel 1e5)
//   candump -L vcan0 | gazestab-can decode --robot config/robots/icub-v2.toml
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <ctime>
#include <string>
#include <vector>

#include "sim/board_emulator.hpp"
#include "can/can_socket.hpp"
#include "common/cli.hpp"
#include "common/input_error.hpp"
#include "config/robot_loader.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "joint_limits.hpp"

namespace {

using namespace gazestab;

std::atomic<bool> g_stop{false};
std::atomic<bool> g_reset{false};
extern "C" void on_signal(int) { g_stop.store(true); }
extern "C" void on_reset_signal(int) { g_reset.store(true); }

constexpr long kTickNs = 1'000'000;
constexpr int kMaxCatchUp = 200;  // ride out a starved guest (UML) up to 200 ms

void add_ns(timespec& t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1'000'000'000L) {
    t.tv_nsec -= 1'000'000'000L;
    ++t.tv_sec;
  }
}
bool before(const timespec& a, const timespec& b) {
  return a.tv_sec < b.tv_sec || (a.tv_sec == b.tv_sec && a.tv_nsec < b.tv_nsec);
}

/// "neck_yaw=12.5" -> home_deg[neck_yaw] = 12.5; an angle outside the joint's limits is refused.
void parse_home(const RobotDescription& robot, const std::vector<std::string>& items, boards::EmulatorOptions& o) {
  for (const auto& item : items) {
    const auto eq = item.find('=');
    const auto j = joint_from_name(item.substr(0, eq));
    if (eq == std::string::npos || !j) {
      throw InputError(fmt::format("--home wants JOINT=DEG with a joint of the robot, got '{}'", item));
    }
    double deg = 0.0;
    if (!CLI::detail::lexical_cast(item.substr(eq + 1), deg)) {
      throw InputError(fmt::format("--home: bad degrees in '{}'", item));
    }
    tools::check_joint_angle(robot, *j, deg, "--home");
    o.home_deg[static_cast<std::size_t>(index(*j))] = deg;
  }
}

struct LoopStats {
  std::uint64_t late_ticks = 0;  ///< ticks run late (caught up)
  std::uint64_t skipped_ticks = 0;
  std::uint32_t send_failures = 0;
};

/// One board loop: drain, step, send. Real-time safe.
void tick(hal::CanSocket& bus, boards::BoardEmulator& emu, LoopStats& stats) {
  hal::CanFrame f;
  while (bus.receive(f) == hal::IoResult::ok) emu.receive(f);
  emu.step_1ms();
  for (const auto& out : emu.outputs()) {
    if (bus.send(out) != hal::IoResult::ok) ++stats.send_failures;
  }
  emu.clear_outputs();
}

void print_state(const boards::BoardEmulator& emu, const LoopStats& stats, const hal::CanSocket& bus) {
  std::string s = fmt::format("gazestab-boards: t={:.3f}s", static_cast<double>(emu.time_ms()) * 1e-3);
  for (int j = 0; j < kNumJoints; ++j) {
    const auto joint = static_cast<Joint>(j);
    s += fmt::format(" {}={:.2f}", name(joint), emu.position_deg(joint));
  }
  s += fmt::format(" late={} skipped={} tx_fail={} tx_full={} refused={}", stats.late_ticks, stats.skipped_ticks,
                   stats.send_failures, bus.status().tx_queue_full, emu.counters().refused_mode);
  fmt::print(stderr, "{}\n", s);
}

/// Runs the ticks whose deadlines passed while we were descheduled (at most kMaxCatchUp, the rest
/// are dropped), so emulated time follows CLOCK_MONOTONIC.
void catch_up(timespec& next, hal::CanSocket& bus, boards::BoardEmulator& emu, LoopStats& stats) {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  int caught = 0;
  for (;;) {
    timespec due = next;
    add_ns(due, kTickNs);
    if (before(now, due)) return;
    next = due;
    if (caught == kMaxCatchUp) {
      ++stats.skipped_ticks;
      continue;
    }
    ++caught;
    ++stats.late_ticks;
    tick(bus, emu, stats);
  }
}

int run(const RobotDescription& robot, const std::string& iface, const boards::EmulatorOptions& options,
        double status_every_s, std::uint32_t reset_silence_ms) {
  hal::CanSocket bus;
  if (!bus.open(iface)) {
    fmt::print(stderr, "gazestab-boards: {}\n", bus.error());
    return 1;
  }
  boards::BoardEmulator emu(robot, options);
  LoopStats stats;
  const auto status_every_ms = static_cast<std::uint64_t>(status_every_s * 1000.0);
  std::uint64_t next_print_ms = status_every_ms;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  while (!g_stop.load()) {
    add_ns(next, kTickNs);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR && !g_stop.load()) {
    }
    if (g_reset.exchange(false)) {
      emu.reset(true, reset_silence_ms);
      fmt::print(stderr, "gazestab-boards: power cycle: every board silent for {} ms, then at firmware defaults\n",
                 reset_silence_ms);
    }
    tick(bus, emu, stats);
    catch_up(next, bus, emu, stats);
    if (status_every_ms != 0 && emu.time_ms() >= next_print_ms) {
      print_state(emu, stats, bus);
      next_print_ms += status_every_ms;
    }
  }
  print_state(emu, stats, bus);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Emulates the robot's head and torso motor boards on a SocketCAN interface", "gazestab-boards"};
  cli::apply(app, "gazestab-boards");
  std::string robot_file;
  std::string iface;
  std::vector<std::string> home;
  boards::EmulatorOptions options;
  double status_every_s = 0.0;
  std::uint32_t reset_silence_ms = 500;
  app.add_option("--robot", robot_file, "robot description (config/robots/*.toml)")->required();
  app.add_option("--iface", iface, "CAN interface, e.g. vcan0")->required();
  app.add_option("--home", home, "start pose JOINT=DEG within the joint's limits (repeatable; default: every joint at 0 deg)");
  app.add_flag("--firmware-defaults", options.firmware_defaults,
               "power-on vel shift 4 and timeout 2000 ms instead of the configured ones");
  app.add_flag("--require-handshake", options.require_protocol_ack,
               "refuse leaving idle before GET_FIRMWARE_VERSION 1.6");
  app.add_option("--status-every", status_every_s, "print the joint positions to stderr every S seconds (0 = never)")
      ->check(cli::finite_in(0.0, 3600.0, "s"));
  app.add_option("--reset-silence-ms", reset_silence_ms,
                 "on SIGUSR1 every board is silent this long (ms), then at its firmware power-on defaults")
      ->check(CLI::Range(0U, 60000U));
  if (const auto status = cli::parse(app, argc, argv)) return *status;
  return cli::run("gazestab-boards", [&] {
    const RobotDescription robot = load_robot_description(robot_file);
    parse_home(robot, home, options);
    struct sigaction sa{};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    struct sigaction reset{};
    reset.sa_handler = on_reset_signal;
    sigemptyset(&reset.sa_mask);
    sigaction(SIGUSR1, &reset, nullptr);
    return run(robot, iface, options, status_every_s, reset_silence_ms);
  });
}
