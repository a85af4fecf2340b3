#include "soak.hpp"

#include <signal.h>
#include <string.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "bus_view.hpp"
#include "config/robot_loader.hpp"
#include "icub_can/icub_can_codec.hpp"
#include "injectors.hpp"
#include "process.hpp"
#include "settings_text.hpp"

namespace gazestab::faults {
namespace {

constexpr double kTorsoDegS = 10.0;
constexpr double kHoldS = 1.0;         // how long a fault with a duration lasts
constexpr double kRecoveryWaitS = 15.0;  // a fault not recovered from by then is reported so

struct Kind {
  const char* name;
  bool needs_safe;  ///< stabilization is unsafe while it lasts: every command must turn zero
  bool eyes_only;   ///< only the eyes are affected: recovery is the eyes commanded again
};
// The fault list as far as the soak can inject it into one running daemon. Another host
// on the eyes leaves the eyes to it (no frame of ours) while the neck stabilizes on; a bad gyro
// makes fused fall back to kFF (the soak's settings), which stabilizes on: neither is "safe".
const Kind kKinds[] = {
    {"bus_off", true, false},          {"error_passive", false, false},
    {"burst", false, false},           {"boards_killed", true, false},
    {"boards_killed_firmware_defaults", true, false},
    {"garbage_encoders", true, false}, {"foreign_commander", false, true},
    {"gyro_nan", false, false},        {"gyro_absurd", false, false},
};

const Kind& kind_of(const std::string& name) {
  return *std::find_if(std::begin(kKinds), std::end(kKinds), [&](const Kind& k) { return name == k.name; });
}

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// VmRSS of `pid` in kB (0 if unreadable).
long rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

std::string fmt_ms(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f ms", s * 1e3);
  return b;
}

struct Fault {
  std::string kind;
  bool needs_safe = false;
  bool eyes_only = false;
  double t_inject = 0.0;
  double t_clear = 0.0;
  std::optional<double> t_safe;       ///< every head command zero, before the fault cleared
  std::optional<double> t_recovered;  ///< a non-zero command after t_clear
  std::vector<std::string> log;       ///< the daemon's event lines meanwhile
};

class Soak {
 public:
  explicit Soak(const SoakOptions& o) : o_(o), robot_(load_robot_description(o.robot_file)), map_(robot_), rng_(o.seed) {}

  int run();

 private:
  bool start_boards(bool firmware_defaults);
  bool start_mtx();
  bool write_settings(std::string& file);
  /// One 10 ms torso host period: the torso command, the bus and the daemon's log read.
  void tick();
  void run_for(double seconds);
  void inject(Fault& f);
  void read_daemon_log();
  int report(int daemon_status, long rss_start, long rss_end) const;

  double now() const { return monotonic_s(); }

  SoakOptions o_;
  RobotDescription robot_;
  JointMap map_;
  std::mt19937 rng_;
  FrameGenerator frames_{0};
  BusView bus_;
  std::unique_ptr<tools::ChildProcess> boards_, mtx_, daemon_;
  std::string pty_;
  double t0_ = 0.0;
  timespec next_{};
  int ticks_ = 0;
  // The head as the daemon commands it: each joint's last VELOCITY_MOVE, its last frame.
  std::array<std::optional<double>, kNumHeadJoints> last_velocity_{};
  std::array<std::optional<HeadCmd>, kNumHeadJoints> last_frame_{};
  std::size_t log_read_ = 0;
  std::string log_partial_;
  std::vector<Fault> faults_;
  // Per-tick fault traffic: frames still to send this fault.
  std::string trickle_;  ///< kind sending a frame stream, "" = none
  int trickle_left_ = 0;
};

bool Soak::start_boards(bool firmware_defaults) {
  std::vector<std::string> argv{o_.boards_exe, "--robot", o_.robot_file, "--iface", "vcan0"};
  if (firmware_defaults) argv.emplace_back("--firmware-defaults");
  boards_ = std::make_unique<tools::ChildProcess>(argv, tools::ChildIo{"", o_.work_dir + "/boards.err", false, false});
  return boards_->started();
}

bool Soak::start_mtx() {
  mtx_ = std::make_unique<tools::ChildProcess>(std::vector<std::string>{o_.mtx_exe, "--gyro-file", "-"},
                                               tools::ChildIo{"", o_.work_dir + "/mtx.err", true, true});
  return mtx_->started() && mtx_->read_line(pty_, 10000) && mtx_->write_stdin("0 0 0 0\n");
}

bool Soak::write_settings(std::string& file) {
  const int timeout_ms = static_cast<int>(200 * o_.slowdown);
  const std::vector<Override> overrides{
      {"", "robot", toml_string(o_.robot_file)},
      {"", "transport", "\"hardware\""},
      {"loop", "rate_hz", "1000.0"},
      {"loop", "command_divider", "10"},  // VELOCITY_MOVE at 100 Hz: the bus load checked
      {"loop", "priority", "0"},
      {"loop", "cpu", "-1"},
      {"loop", "lock_memory", "false"},
      {"can", "iface", "\"vcan0\""},
      {"can", "encoder_timeout_ms", std::to_string(timeout_ms)},
      {"imu", "port", toml_string(pty_)},
      {"imu", "timeout_ms", std::to_string(timeout_ms)},
      {"estimation", "source", "\"fused\""},
      {"estimation", "imu_fallback", "\"kff\""},
      {"estimation", "bias_samples", "100"},
      {"log", "file", "\"\""},
      {"log", "summary_period_s", "60.0"},
      {"control", "socket", "\"\""},
  };
  std::vector<std::string> missing;
  const std::string text = override_settings(read_text(o_.base_settings), overrides, "soak", missing);
  for (const auto& key : missing) std::fprintf(stderr, "soak: %s has no key %s\n", o_.base_settings.c_str(), key.c_str());
  file = o_.work_dir + "/soak.toml";
  std::ofstream(file) << text;
  return missing.empty();
}

void Soak::read_daemon_log() {
  const std::string& out = daemon_->read_available(0);
  for (; log_read_ < out.size(); ++log_read_) {
    const char c = out[log_read_];
    if (c != '\n') {
      log_partial_ += c;
      continue;
    }
    const bool event = log_partial_.rfind("gazestab: ", 0) == 0;
    if (event) std::printf("soak: %+9.3f s  daemon: %s\n", now() - t0_, log_partial_.c_str());
    if (event && !faults_.empty() && !faults_.back().t_recovered) faults_.back().log.push_back(log_partial_);
    log_partial_.clear();
  }
}

void Soak::tick() {
  const double t = now() - t0_;
  bus_.send(icub_can::velocity_move(robot_.joint(Joint::torso_yaw).can,
                                    std::fmod(t, 2.0) < 1.0 ? kTorsoDegS : -kTorsoDegS, 1e6));
  if (ticks_ % 100 == 0) {  // the torso board may have restarted
    bus_.send(icub_can::encode_set_control_mode(map_.address_of(Joint::torso_yaw), icub_can::ControlMode::velocity));
  }
  if (trickle_left_ > 0) {
    --trickle_left_;
    if (trickle_ == "garbage_encoders") {
      for (int i = 0; i < 5; ++i) bus_.send(frames_.data(0x131));  // a frame every 2 ms
    } else {
      bus_.send(foreign_velocity_frame(robot_.joint(Joint::eyes_version).can, 0, 30.0));
    }
  }
  next_.tv_nsec += 10'000'000;
  if (next_.tv_nsec >= 1'000'000'000) next_.tv_nsec -= 1'000'000'000, ++next_.tv_sec;
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next_, nullptr);
  ++ticks_;
  bus_.drain();
  for (const auto& r : bus_.log()) {
    const auto c = head_command(map_, r);
    if (!c) continue;
    last_frame_[c->joint] = c;
    if (c->velocity) last_velocity_[c->joint] = c->deg_s;
    const bool all_zero = std::all_of(last_velocity_.begin(), last_velocity_.end(),
                                      [](const auto& v) { return v && *v == 0.0; });
    if (faults_.empty()) continue;
    auto& f = faults_.back();
    // Safe while the fault lasts (t_clear 0: it is still being injected).
    if (c->velocity && all_zero && !f.t_safe && c->t >= f.t_inject && (f.t_clear == 0.0 || c->t <= f.t_clear)) {
      f.t_safe = c->t;
    }
    const bool watched = !f.eyes_only || c->joint >= 3;  // head joint order: neck, then eyes
    if (c->velocity && c->deg_s != 0.0 && watched && f.t_clear > 0.0 && !f.t_recovered && c->t >= f.t_clear) {
      f.t_recovered = c->t;
    }
  }
  bus_.clear_log();
  read_daemon_log();
}

void Soak::run_for(double seconds) {
  const double end = now() + seconds;
  while (now() < end) tick();
}

void Soak::inject(Fault& f) {
  const auto hold = [&] { run_for(kHoldS); };
  f.t_inject = now();
  if (f.kind == "bus_off") {
    send_bus_error(bus_, BusError::bus_off);
    hold();
    send_bus_error(bus_, BusError::restarted);
  } else if (f.kind == "error_passive") {
    send_bus_error(bus_, BusError::error_passive);
    hold();
    send_bus_error(bus_, BusError::error_active);
  } else if (f.kind == "burst") {
    for (int i = 0; i < 2000; ++i) bus_.send_waiting(frames_.any(), 100);
  } else if (f.kind == "boards_killed" || f.kind == "boards_killed_firmware_defaults") {
    boards_->stop();
    hold();
    start_boards(f.kind != "boards_killed");
  } else if (f.kind == "garbage_encoders" || f.kind == "foreign_commander") {
    trickle_ = f.kind;
    trickle_left_ = f.kind == "garbage_encoders" ? 100 : 150;
    while (trickle_left_ > 0) tick();
  } else if (f.kind == "gyro_nan" || f.kind == "gyro_absurd") {
    // gazestab-mtx reads deg/s: 57296 deg/s is 1000 rad/s, beyond any [imu] gyro_range_deg_s.
    mtx_->write_stdin(f.kind == "gyro_nan" ? "0 nan nan nan\n" : "0 57296 -57296 57296\n");
    hold();
    mtx_->write_stdin("0 0 0 0\n");
  }
  f.t_clear = now();
}

int Soak::run() {
  std::string error;
  if (!bus_.open("vcan0", kCommandsAndBoard2, error)) {
    std::fprintf(stderr, "soak: %s\n", error.c_str());
    return 2;
  }
  std::string settings;
  if (!start_boards(false) || !start_mtx() || !write_settings(settings)) return 2;
  daemon_ = std::make_unique<tools::ChildProcess>(
      std::vector<std::string>{o_.daemon_exe, "run", "--config", settings},
      tools::ChildIo{"", o_.work_dir + "/daemon.err", false, true});
  if (!daemon_->started()) return 2;
  frames_ = FrameGenerator(o_.seed);
  t0_ = now();
  clock_gettime(CLOCK_MONOTONIC, &next_);
  std::printf("soak: seed %u, %.1f min, the daemon at 1000 Hz (VELOCITY_MOVE at 100 Hz), fused with kFF fall-back\n",
              o_.seed, o_.minutes);
  // Up: stabilizing, then the RSS once the start-up has allocated what it will.
  while (now() - t0_ < 60.0 * o_.slowdown && std::none_of(last_velocity_.begin(), last_velocity_.end(),
                                                          [](const auto& v) { return v && *v != 0.0; })) {
    tick();
  }
  run_for(2.0);
  const long rss_start = rss_kb(daemon_->pid());
  std::vector<std::string> kinds = o_.kinds;
  if (kinds.empty()) kinds = soak_fault_kinds();
  std::uniform_int_distribution<std::size_t> pick(0, kinds.size() - 1);
  std::uniform_real_distribution<double> gap(2.0, 6.0);
  const double end = t0_ + o_.minutes * 60.0;
  while (now() + kHoldS + kRecoveryWaitS < end && daemon_->running()) {
    run_for(gap(rng_));
    Fault f;
    f.kind = kinds[pick(rng_)];
    f.needs_safe = kind_of(f.kind).needs_safe;
    f.eyes_only = kind_of(f.kind).eyes_only;
    std::printf("soak: %+9.3f s  inject %s\n", now() - t0_, f.kind.c_str());
    faults_.push_back(f);
    inject(faults_.back());
    const double give_up = now() + kRecoveryWaitS;
    while (!faults_.back().t_recovered && now() < give_up) tick();
    const auto& done = faults_.back();
    std::printf("soak: %+9.3f s  %s: safe %s, recovered %s\n", now() - t0_, done.kind.c_str(),
                done.t_safe ? fmt_ms(*done.t_safe - done.t_inject).c_str() : "never",
                done.t_recovered ? fmt_ms(*done.t_recovered - done.t_clear).c_str() : "never");
  }
  run_for(std::max(0.0, end - now()));
  const long rss_end = rss_kb(daemon_->pid());
  const int stop_signal = std::array<int, 3>{SIGTERM, SIGINT, SIGHUP}[rng_() % 3];
  daemon_->signal(stop_signal);
  const double t_stop = now();
  while (daemon_->running() && now() - t_stop < 15.0) tick();
  for (int i = 0; i < 50; ++i) tick();
  const int status = daemon_->wait_exit(1000);
  read_daemon_log();
  std::printf("soak: stopped the daemon with SIG%s: exit %d\n", sigabbrev_np(stop_signal), status);
  return report(status, rss_start, rss_end);
}

int Soak::report(int daemon_status, long rss_start, long rss_end) const {
  bool ok = daemon_status == 0;
  const std::string& out = daemon_->output();
  const auto summary = out.find("gazestab: stopped");
  ok = ok && summary != std::string::npos;
  std::printf("soak: ---- report (seed %u, %.1f min) ----\n", o_.seed, o_.minutes);
  if (summary != std::string::npos) std::printf("%s", out.substr(summary).c_str());
  std::printf("soak: daemon RSS at start %ld kB, at the end %ld kB (%+ld kB)\n", rss_start, rss_end, rss_end - rss_start);
  bool safe_stop = true;
  for (std::size_t j = 0; j < kNumHeadJoints; ++j) {
    const auto& last = last_frame_[j];
    safe_stop = safe_stop && last && !last->velocity &&
                last->mode == static_cast<std::uint8_t>(icub_can::ControlMode::position) && last_velocity_[j] == 0.0;
  }
  std::printf("soak: the stop: %s\n", safe_stop ? "VELOCITY_MOVE 0 then position mode on every head joint"
                                                  : "NOT VELOCITY_MOVE 0 then position mode on every head joint");
  ok = ok && safe_stop;
  std::printf("soak: %-32s %8s %8s %6s %12s %10s %14s %10s\n", "fault", "injected", "detected", "unsafe", "safe max",
              "not safe", "recovery max", "not back");
  int injected = 0, detected = 0;
  for (const auto& kind : soak_fault_kinds()) {
    int n = 0, logged = 0, never_safe = 0, never_back = 0;
    double safe_max = 0.0, back_max = 0.0;
    bool unsafe = false;
    for (const auto& f : faults_) {
      if (f.kind != kind) continue;
      ++n;
      unsafe = f.needs_safe;
      logged += f.log.empty() ? 0 : 1;
      if (f.t_safe) safe_max = std::max(safe_max, *f.t_safe - f.t_inject);
      never_safe += f.needs_safe && !f.t_safe ? 1 : 0;
      if (f.t_recovered) back_max = std::max(back_max, *f.t_recovered - f.t_clear);
      never_back += f.t_recovered ? 0 : 1;
    }
    if (n == 0) continue;
    injected += n;
    detected += logged;
    ok = ok && never_safe == 0 && never_back == 0;
    std::printf("soak: %-32s %8d %8d %6s %12s %10d %14s %10d\n", kind.c_str(), n, logged, unsafe ? "yes" : "no",
                fmt_ms(safe_max).c_str(), never_safe, fmt_ms(back_max).c_str(), never_back);
  }
  std::printf("soak: faults injected %d, detected (a daemon log line while it lasted) %d\n", injected, detected);
  std::printf("soak: %s\n", ok ? "PASS" : "FAIL (see above: exit status, the stop, a fault never safe or never recovered)");
  return ok ? 0 : 1;
}

}  // namespace

const std::vector<std::string>& soak_fault_kinds() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& k : kKinds) v.emplace_back(k.name);
    return v;
  }();
  return names;
}

int run_soak(const SoakOptions& options) { return Soak(options).run(); }

}  // namespace gazestab::faults
