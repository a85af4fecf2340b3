// gazestab: the gaze-stabilization daemon.
//   gazestab run [--config FILE] [--duration S]   (FILE: /etc/gazestab/gazestab.toml installed,
//                                                  the simulated head in the build tree: app/settings_paths.hpp)
//   gazestab check-config FILE
//   gazestab config-reference [FILE]
//   gazestab bench-loop --config FILE --rate HZ --duration S --json OUT
//   gazestab identify --config FILE --out MODEL.toml
//   gazestab check-system [--config FILE]
// Exit status: 0 done; 1 an error (a device that cannot be opened, ...); 2 a refused
// configuration; 3 identify refused or distrusted its fit; 4 run or bench-loop ended without
// the IMU the configured source (ifb, fused) needs ever becoming ready (port never open, its
// configuration never succeeded, or no gyro sample after it); 5 the system lacks a must:
// check-system found one missing, or run / bench-loop refused to start under [loop]
// require_realtime (SCHED_FIFO or mlockall refused).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>

#include "app/daemon.hpp"
#include "app/identify.hpp"
#include "app/settings.hpp"
#include "app/settings_paths.hpp"
#include "app/settings_schema.hpp"
#include "app/system_check.hpp"
#include "common/message.hpp"
#include "common/version.hpp"
#include "config/config_error.hpp"

namespace {

using gazestab::Priority;
using gazestab::say;
using gazestab::say_to_stderr;

std::atomic<bool> g_stop{false};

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

int run(const std::string& config, std::optional<double> duration) {
  const auto settings = gazestab::app::load_settings(config);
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
             "re-enabled {}; foreign head commands {} in {} episodes",
             io.board_retries, io.boards_failed, io.mode_queries, io.board_handshake_timeouts,
             io.board_confirm_timeouts, io.board_resets_detected, io.board_backoff_retries,
             io.board_reenable_requests, io.board_reenables, io.foreign_command_frames,
             io.foreign_command_episodes);
  say(Priority::info, "sensors: encoder positions rejected outside the limits {}, jumping {}, re-anchored {}; "
             "gyro samples rejected {}; IMU checksum failures {}, garbled episodes {}, configuration "
             "failures {}, reconnects {}",
             io.encoder_out_of_limits, io.encoder_jumps, io.encoder_reanchors, io.gyro_rejected,
             io.imu_bad_checksums, io.imu_garbled, io.imu_config_failures, io.imu_reconnects);
  say(Priority::info, "{}", gazestab::app::describe(result.memory));
  return imu_exit_status(result);
}

/// The loop at `rate_hz`, commands still at the configured command rate (the divider grows
/// with the loop rate, so the bus load the configuration was checked for holds).
int bench_loop(const std::string& config, double rate_hz, double duration, const std::string& json) {
  auto settings = gazestab::app::load_settings(config);
  auto& c = settings.controller;
  const double command_rate = c.rate_hz / c.command_divider;
  c.rate_hz = rate_hz;
  c.command_divider = std::max(1, static_cast<int>(std::lround(rate_hz / command_rate)));
  install_signal_handlers();
  gazestab::app::RunOptions options;
  options.duration_s = duration;
  options.print_summary_lines = false;
  const auto result = gazestab::app::run_daemon(settings, options, g_stop);
  std::ofstream(json) << gazestab::app::timing_json(result.timing);
  say(Priority::info, "{}\nwrote {}", gazestab::app::describe(result.timing), json);
  return imu_exit_status(result);
}

/// Exit 0 with MODEL.toml written; 3 when the run stopped or a fit is not trusted (no file).
int identify(const std::string& config, const std::string& out) {
  const auto settings = gazestab::app::load_settings(config);
  install_signal_handlers();
  try {
    const auto report = gazestab::app::identify_to_file(settings, out, g_stop);
    say(Priority::info, "{}", gazestab::app::describe(report));
    if (report.distrust.empty()) {
      say(Priority::info, "wrote {}", out);
      return 0;
    }
    for (const auto& why : report.distrust) say_to_stderr(Priority::warning, "gazestab identify: not trusted: {}", why);
    say_to_stderr(Priority::error, "gazestab identify: refused: {} not written", out);
  } catch (const gazestab::app::IdentifyRefused& e) {
    say_to_stderr(Priority::error, "gazestab identify: refused: {}; {} not written", e.what(), out);
  }
  return 3;
}

/// One line per check; exit 5 when a must is missing.
int check_system(const std::string& config) {
  const auto settings = gazestab::app::load_settings(config);
  const auto lines = gazestab::app::check_system(settings, gazestab::app::read_system(settings));
  fmt::print("{}", gazestab::app::render(lines));
  return gazestab::app::musts_met(lines) ? 0 : gazestab::app::kExitSystemRefused;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gazestab: hard real-time gaze stabilization for the iCub head"};
  app.set_version_flag("--version", gazestab::version_line("gazestab"));
  app.require_subcommand(1);

  std::string run_config = gazestab::app::default_settings_file("gazestab.toml").string();
  std::optional<double> duration;
  auto* run_cmd = app.add_subcommand("run", "run the stabilizer (default: the simulated head)");
  run_cmd->add_option("--config", run_config, "runtime settings (TOML)")->check(CLI::ExistingFile)->capture_default_str();
  run_cmd->add_option("--duration", duration, "stop after S seconds")->check(CLI::PositiveNumber);

  std::string check_file;
  auto* check_cmd = app.add_subcommand("check-config", "validate a settings file and exit");
  check_cmd->add_option("FILE", check_file, "runtime settings (TOML)")->required();

  std::string reference_file;
  auto* reference_cmd = app.add_subcommand(
      "config-reference",
      "print every settings key (Markdown); with FILE, FILE rewritten with the reference comments "
      "(config/gazestab.toml is exactly that for itself)");
  reference_cmd->add_option("FILE", reference_file, "runtime settings (TOML)")->check(CLI::ExistingFile);

  std::string bench_config, bench_json;
  double bench_rate = 1000.0, bench_duration = 10.0;
  auto* bench_cmd = app.add_subcommand("bench-loop", "run the loop and write its timing as JSON");
  bench_cmd->add_option("--config", bench_config, "runtime settings (TOML)")->required();
  bench_cmd->add_option("--rate", bench_rate, "loop rate, Hz")->required()->check(CLI::Range(10.0, 10000.0));
  bench_cmd->add_option("--duration", bench_duration, "seconds")->required()->check(CLI::PositiveNumber);
  bench_cmd->add_option("--json", bench_json, "output file")->required();

  std::string identify_config, identify_out;
  auto* identify_cmd = app.add_subcommand(
      "identify", "measure the head's joint responses and the gyro's latency; write the model keys");
  identify_cmd->add_option("--config", identify_config, "runtime settings (TOML)")->required()->check(CLI::ExistingFile);
  identify_cmd->add_option("--out", identify_out, "the model file to write (TOML)")->required();

  std::string system_config = gazestab::app::default_settings_file("gazestab.toml").string();
  auto* system_cmd = app.add_subcommand(
      "check-system", "check what the configured real-time setup, CPU, CAN interface and serial port need");
  system_cmd->add_option("--config", system_config, "runtime settings (TOML)")->check(CLI::ExistingFile);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run_cmd) return run(run_config, duration);
    if (*identify_cmd) return identify(identify_config, identify_out);
    if (*bench_cmd) return bench_loop(bench_config, bench_rate, bench_duration, bench_json);
    if (*system_cmd) return check_system(system_config);
    if (*reference_cmd) {
      fmt::print("{}", reference_file.empty()
                           ? gazestab::app::schema::render_reference()
                           : gazestab::app::schema::render_settings_file(reference_file));
      return 0;
    }
    gazestab::app::load_settings(check_file);
    say(Priority::info, "{}: ok", check_file);
    return 0;
  } catch (const gazestab::app::RealtimeRefused& e) {
    fmt::print(stderr, "gazestab: refused to start: {} ([loop] require_realtime = true)\n", e.what());
    return gazestab::app::kExitSystemRefused;
  } catch (const gazestab::ConfigError& e) {
    say_to_stderr(Priority::error, "gazestab: refused: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    say_to_stderr(Priority::error, "gazestab: {}", e.what());
    return 1;
  }
}
