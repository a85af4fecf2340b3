// gazestab: the gaze-stabilization daemon. CONFIG (runtime settings) is positional or
// --config CONFIG, before or after the subcommand (docs/cli.md, the convention of every tool):
//   gazestab run [CONFIG] [--duration S] [--control-socket PATH]
//                                                 (CONFIG: /etc/gazestab/gazestab.toml installed,
//                                                  the simulated head in the build tree: app/settings_paths.hpp)
//   gazestab ctl SOCKET CMD...                     (docs/control.md)
//   gazestab check-config CONFIG
//   gazestab config-reference [CONFIG]
//   gazestab bench-loop CONFIG --rate HZ --duration S --json OUT [--histogram FILE]
//   gazestab identify CONFIG --out MODEL.toml [--torso [--torso-duration S]]
//   gazestab check-system [CONFIG]
// Exit status: 0 done; 1 a failure while running (a device that cannot be opened, no daemon at
// the control socket or its error reply, ...); 2 bad usage or a refused configuration; 3
// identify refused or distrusted its fit; 4 run or bench-loop ended without the IMU the
// configured source (ifb, fused) needs ever becoming ready (port never open, its configuration
// never succeeded, or no gyro sample after it); 5 the system lacks a must: check-system found
// one missing, or run / bench-loop refused to start under [loop] require_realtime (SCHED_FIFO
// or mlockall refused).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "app/control_protocol.hpp"
#include "app/daemon.hpp"
#include "app/identify.hpp"
#include "app/settings.hpp"
#include "app/settings_paths.hpp"
#include "app/settings_schema.hpp"
#include "app/system_check.hpp"
#include "app/timing_report.hpp"
#include "common/cli.hpp"
#include "common/message.hpp"
#include "os/unix_stream.hpp"

namespace {

using gazestab::Priority;
using gazestab::say;
using gazestab::say_to_stderr;

std::atomic<bool> g_stop{false};

std::string command_line(int argc, char** argv) {
  std::string line = argv[0];
  for (int i = 1; i < argc; ++i) line += fmt::format(" {}", argv[i]);
  return line;
}

void on_signal(int /*signal*/) { g_stop.store(true); }

/// SIGINT, SIGTERM and SIGHUP (a closed terminal or a session ending) all stop the same way:
/// every velocity reference zero, then position mode. SIGHUP's default would kill the daemon
/// with the head still moving at the last velocity until the boards' watchdog.
void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = &on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGHUP, &action, nullptr);
}

/// 4 (and why on stderr) when the configured source needed an IMU that never became ready.
int imu_exit_status(const gazestab::app::RunResult& result) {
  if (result.imu_requirement_met) return 0;
  say_to_stderr(Priority::error, "gazestab: the IMU the configured source needs never became ready");
  return 4;
}

int run(const std::string& config, std::optional<double> duration,
        const std::optional<std::string>& control_socket) {
  auto settings = gazestab::app::load_settings(config);
  if (control_socket) settings.control.socket = *control_socket;
  install_signal_handlers();
  gazestab::app::RunOptions options;
  options.duration_s = duration;
  const auto result = gazestab::app::run_daemon(settings, options, g_stop);
  say(Priority::info, "gazestab: stopped; velocity references zero, head boards in position mode\n{}",
      gazestab::app::describe(result.timing));
  const auto& io = result.counters.io;
  say(Priority::info, "log records dropped {}, CAN sends refused (queue full) {}, failed {}, CAN frames "
             "dropped by the kernel {}, CAN error frames {}, safe cycles {}",
             result.log_dropped, io.can_tx_full, io.can_tx_errors, result.can.rx_dropped,
             result.can.error_frames, result.counters.safe_cycles);
  say(Priority::info, "head boards: enable retries {}, given up {}, mode queries {}, handshake timeouts {}, "
             "confirm timeouts {}, resets detected {}, back-off retries {}, re-enable requests {}, "
             "re-enabled {}; foreign head commands {} in {} episodes; torso broadcast requests {}",
             io.board_retries, io.boards_failed, io.mode_queries, io.board_handshake_timeouts,
             io.board_confirm_timeouts, io.board_resets_detected, io.board_backoff_retries,
             io.board_reenable_requests, io.board_reenables, io.foreign_command_frames,
             io.foreign_command_episodes, io.torso_bcast_requests);
  say(Priority::info, "sensors: encoder positions rejected outside the limits {}, jumping {}, re-anchored {}; "
             "gyro samples rejected {}; IMU checksum failures {}, garbled episodes {}, configuration "
             "failures {}, reconnects {}",
             io.encoder_out_of_limits, io.encoder_jumps, io.encoder_reanchors, io.gyro_rejected,
             io.imu_bad_checksums, io.imu_garbled, io.imu_config_failures, io.imu_reconnects);
  say(Priority::info, "{}", gazestab::app::describe(result.memory));
  return imu_exit_status(result);
}

/// Writes `text` to `path`; false, and why on stderr, when it cannot (a missing directory, a
/// full disk: the error of the close counts too).
bool write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "we");
  bool ok = f != nullptr && std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (f != nullptr && std::fclose(f) != 0) ok = false;
  if (!ok) say_to_stderr(Priority::error, "gazestab: cannot write {}: {}", path, std::strerror(errno));
  return ok;
}

struct BenchOptions {
  std::string config, json, histogram;
  double rate_hz = 1000.0, duration_s = 10.0;
};

/// The loop at `rate_hz`, commands still at the configured command rate (the divider grows
/// with the loop rate, so the bus load the configuration was checked for holds). Exit 1 when a
/// file cannot be written.
int bench_loop(const BenchOptions& bench, const std::string& command_line) {
  auto settings = gazestab::app::load_settings(bench.config);
  auto& c = settings.controller;
  const double command_rate = c.rate_hz / c.command_divider;
  c.rate_hz = bench.rate_hz;
  c.command_divider = std::max(1, static_cast<int>(std::lround(bench.rate_hz / command_rate)));
  settings.control.socket.clear();  // the loop alone is measured
  install_signal_handlers();
  gazestab::app::RunOptions options;
  options.duration_s = bench.duration_s;
  options.print_summary_lines = false;
  const auto result = gazestab::app::run_daemon(settings, options, g_stop);
  say(Priority::info, "{}\ncontrol thread CPU {:.1f} ms per second", gazestab::app::describe(result.timing),
      1e3 * gazestab::app::cpu_share(result));
  const gazestab::app::BenchContext context{command_line, bench.rate_hz, gazestab::hal::read_kernel()};
  if (!write_file(bench.json, gazestab::app::bench_json(result, context))) return 1;
  say(Priority::info, "wrote {}", bench.json);
  if (!bench.histogram.empty()) {
    if (!write_file(bench.histogram, gazestab::app::cyclictest_histogram(result.timing))) return 1;
    say(Priority::info, "wrote {}", bench.histogram);
  }
  return imu_exit_status(result);
}

struct IdentifyOptions {
  std::string out;
  bool torso = false;  ///< the torso's response instead of the head's
  double torso_duration_s = gazestab::app::kIdentifyTorsoDurationS;
};

/// Exit 0 with MODEL.toml written; 3 when the run stopped or a fit is not trusted (no file).
int identify(const std::string& config, const IdentifyOptions& options) {
  const auto settings = gazestab::app::load_settings(config);
  install_signal_handlers();
  const std::string& out = options.out;
  try {
    const auto report = [&] {
      if (options.torso) {
        const auto r = gazestab::app::identify_torso_to_file(settings, out, options.torso_duration_s, g_stop);
        say(Priority::info, "{}", gazestab::app::describe(r));
        return r.distrust;
      }
      const auto r = gazestab::app::identify_to_file(settings, out, g_stop);
      say(Priority::info, "{}", gazestab::app::describe(r));
      return r.distrust;
    }();
    if (report.empty()) {
      say(Priority::info, "wrote {}", out);
      return 0;
    }
    for (const auto& why : report) say_to_stderr(Priority::warning, "gazestab identify: not trusted: {}", why);
    say_to_stderr(Priority::error, "gazestab identify: refused: {} not written", out);
  } catch (const gazestab::app::IdentifyRefused& e) {
    say_to_stderr(Priority::error, "gazestab identify: refused: {}; {} not written", e.what(), out);
  }
  return 3;
}

/// One request to a running daemon's control socket; the reply's detail on stdout (status: its
/// JSON object). Exit 2: a request the protocol refuses (not sent); 1: no daemon there, no reply,
/// or its error reply.
int ctl(const std::string& socket, const std::vector<std::string>& words) {
  constexpr int kReplyTimeoutMs = 5000;
  std::string line;
  for (const auto& w : words) line += (line.empty() ? "" : " ") + w;
  const auto parsed = gazestab::app::parse_command(line);
  if (!parsed.command) {
    say_to_stderr(Priority::error, "gazestab ctl: {}", parsed.error);
    return 2;
  }
  const auto stream = gazestab::hal::connect_unix(socket);
  if (!stream.write_all(gazestab::app::format_command(*parsed.command) + "\n", kReplyTimeoutMs)) {
    throw std::runtime_error(socket + ": the request could not be sent");
  }
  std::string reply;
  std::array<char, 4096> buffer{};
  while (reply.find('\n') == std::string::npos) {
    if (!stream.wait_readable(kReplyTimeoutMs)) throw std::runtime_error(socket + ": no reply within 5 s");
    const auto n = stream.read(buffer);
    if (n <= 0) throw std::runtime_error(socket + ": the daemon closed the connection without a reply");
    reply.append(buffer.data(), static_cast<std::size_t>(n));
  }
  const auto answer = gazestab::app::parse_reply(reply.substr(0, reply.find('\n')));
  if (!answer.ok) {
    say_to_stderr(Priority::error, "gazestab ctl: {}", answer.text);
    return 1;
  }
  if (!answer.text.empty()) fmt::print("{}\n", answer.text);
  return 0;
}

/// One line per check; exit 5 when a must is missing.
int check_system(const std::string& config) {
  const auto settings = gazestab::app::load_settings(config);
  const auto lines = gazestab::app::check_system(settings, gazestab::app::read_system(settings));
  fmt::print("{}", gazestab::app::render(lines));
  return gazestab::app::musts_met(lines) ? 0 : gazestab::app::kExitSystemRefused;
}

/// The settings' warnings on stderr, then "FILE: ok".
int check_config(const std::string& file) {
  const auto checked = gazestab::app::load_settings(file);
  for (const auto& warning : gazestab::app::settings_warnings(checked)) {
    say_to_stderr(Priority::warning, "gazestab: warning: {}", warning);
  }
  say(Priority::info, "{}: ok", file);
  return 0;
}

/// The settings file of the subcommand that ran: the one given, else run's and check-system's
/// default; "" when the subcommand needs one and none was given.
std::string settings_file_for(const CLI::App& subcommand, const std::string& given) {
  const bool has_default = subcommand.get_name() == "run" || subcommand.get_name() == "check-system";
  return !given.empty() || !has_default ? given : gazestab::app::default_settings_file("gazestab.toml").string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gazestab: hard real-time gaze stabilization for the iCub head", "gazestab"};
  gazestab::cli::apply(app, "gazestab");
  app.require_subcommand(1);
  std::string config;
  gazestab::cli::add_config(app, config,
                            "runtime settings (TOML): required by check-config, bench-loop and identify; run and "
                            "check-system default to " + gazestab::app::default_settings_file("gazestab.toml").string() +
                            "; the file config-reference rewrites");

  std::optional<double> duration;
  auto* run_cmd = app.add_subcommand("run", "run the stabilizer (default: the simulated head)");
  run_cmd->add_option("--duration", duration, "stop after S seconds (default: until SIGINT/SIGTERM/SIGHUP)")
      ->check(gazestab::cli::positive());
  std::optional<std::string> control_socket;
  run_cmd->add_option("--control-socket", control_socket,
                      "the control socket's path, instead of [control] socket (\"\" = none)");

  std::string ctl_socket;
  std::vector<std::string> ctl_words;
  auto* ctl_cmd = app.add_subcommand(
      "ctl", "one request to a running daemon: status | enable | disable | source kff|ifb|fused|none | "
             "hold | depth M|fixation_point | log start FILE | log stop [FILE] (docs/control.md)");
  ctl_cmd->add_option("SOCKET", ctl_socket, "the daemon's control socket ([control] socket)")->required();
  ctl_cmd->add_option("CMD", ctl_words, "the request and its arguments")->required();

  app.add_subcommand("check-config", "validate a settings file and exit");

  auto* reference_cmd = app.add_subcommand(
      "config-reference",
      "print every settings key (Markdown); with CONFIG, CONFIG rewritten with the reference comments "
      "(config/gazestab.toml is exactly that for itself)");

  BenchOptions bench;
  auto* bench_cmd = app.add_subcommand("bench-loop", "run the loop and write its timing as JSON");
  bench_cmd->add_option("--rate", bench.rate_hz, "loop rate, Hz")
      ->required()
      ->check(gazestab::cli::finite_in(gazestab::app::kMinLoopRateHz, gazestab::app::kMaxLoopRateHz, "Hz"));
  bench_cmd->add_option("--duration", bench.duration_s, "run time, s")->required()->check(gazestab::cli::positive());
  bench_cmd->add_option("--json", bench.json, "output file")->required();
  bench_cmd->add_option("--histogram", bench.histogram,
                        "also write the wake-up and compute histograms here, in cyclictest's -h format");

  IdentifyOptions identify_options;
  auto* identify_cmd = app.add_subcommand(
      "identify", "measure the head's joint responses and the gyro's latency (--torso: the torso's "
                  "response while its own host moves it); write the model keys");
  identify_cmd->add_option("--out", identify_options.out, "the model file to write (TOML)")->required();
  auto* torso_flag = identify_cmd->add_flag(
      "--torso", identify_options.torso,
      "identify the torso passively (its host's commands sniffed, the head held still) instead of the head");
  identify_cmd->add_option("--torso-duration", identify_options.torso_duration_s, "how long to record the torso, s")
      ->check(gazestab::cli::positive())
      ->needs(torso_flag);

  auto* system_cmd = app.add_subcommand(
      "check-system", "check what the configured real-time setup, CPU, CAN interface and serial port need");

  gazestab::cli::list_program_options(app);
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;
  const CLI::App& subcommand = *app.get_subcommands().front();
  const std::string settings = settings_file_for(subcommand, config);
  if (settings.empty() && &subcommand != ctl_cmd && &subcommand != reference_cmd) {
    return gazestab::cli::refuse("gazestab", subcommand.get_name() + ": a settings file is required (CONFIG or --config CONFIG)");
  }
  return gazestab::cli::run("gazestab", [&] {
    try {
      if (*run_cmd) return run(settings, duration, control_socket);
      if (*ctl_cmd) return ctl(ctl_socket, ctl_words);
      if (*identify_cmd) return identify(settings, identify_options);
      if (*bench_cmd) {
        bench.config = settings;
        return bench_loop(bench, command_line(argc, argv));
      }
      if (*system_cmd) return check_system(settings);
      if (*reference_cmd) {
        fmt::print("{}", settings.empty() ? gazestab::app::schema::render_reference()
                                          : gazestab::app::schema::render_settings_file(settings));
        return 0;
      }
      return check_config(settings);
    } catch (const gazestab::app::RealtimeRefused& e) {
      say_to_stderr(Priority::error, "gazestab: refused to start: {} ([loop] require_realtime = true)", e.what());
      return gazestab::app::kExitSystemRefused;
    }
  });
}
