#include "app/identify.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>

#include "app/daemon.hpp"
#include "identification/excitation.hpp"
#include "identification/torso_fit.hpp"
#include "kinematics/head_kinematics.hpp"
#include "loop/bus_load.hpp"
#include "loop/controller.hpp"
#include "loop/head_io.hpp"
#include "os/clock.hpp"

namespace gazestab::app {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kExcursionRad = 5.0 * kDeg;     ///< +-5 deg per joint at most
constexpr double kMinWindowRad = 2.0 * kDeg;     ///< a pose with less room is refused
constexpr double kLimitMarginRad = 2.0 * kDeg;   ///< the excitation keeps this far from a limit
constexpr double kWindowSlackRad = 1.0 * kDeg;   ///< beyond its window: the run stops
constexpr double kHeldSlackRad = 1.0 * kDeg;     ///< a held head joint drifting this far: stop
constexpr double kTorsoStillRad = 0.5 * kDeg;    ///< the torso moving this far: stop
constexpr double kStartTimeoutS = 10.0;
constexpr double kTorsoSilentS = 5.0;            ///< no torso command for this long: stop
constexpr double kStillS = 1.0;
constexpr std::int64_t kShutdownSpacingNs = 2'000'000;  ///< the boards drop back-to-back frames
constexpr std::array<std::string_view, kNumHeadJoints> kHeadJointNames{
    "neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "eyes_version", "eyes_vergence"};

std::size_t part_index(int head_joint) { return static_cast<std::size_t>(kNumTorsoJoints + head_joint); }

/// Simulated time (steps of the period, no sleeping) or the monotonic clock.
class Clock {
 public:
  explicit Clock(bool simulated)
      : simulated_(simulated), next_ns_(simulated ? 0 : hal::monotonic_ns()), now_ns_(next_ns_) {}
  std::int64_t tick(std::int64_t period_ns) {
    next_ns_ += period_ns;
    if (!simulated_) hal::sleep_until_ns(next_ns_);
    now_ns_ = simulated_ ? next_ns_ : hal::monotonic_ns();
    return now_ns_;
  }
  std::int64_t now_ns() const { return now_ns_; }

 private:
  bool simulated_;
  std::int64_t next_ns_;
  std::int64_t now_ns_;
};

/// What a run records: the head's responses (the gyro needed, the torso still) or the torso's
/// (the head held at zero velocity, the gyro not needed, the torso moved by its own host).
enum class Subject { head, torso };

loop::HeadIoParams io_params(const Settings& s, Subject subject) {
  loop::HeadIoParams p = loop::head_io_params(s.controller);
  p.command_divider = kIdentifyCommandDivider;
  // The head's fits need the gyro whatever the source; the torso's do not.
  p.configure_imu = subject == Subject::head ? s.controller.configure_imu : false;
  // The motion plausibility monitor judges against the model identify is here to measure (a
  // plant unlike it trips it at the first pulse); the run's own checks bound every pulse.
  p.plausibility.enabled = false;
  return p;
}

/// The head I/O of the run: one cycle per tick, every fault a safe stop and a refusal.
class Run {
 public:
  Run(const Settings& s, loop::Transport& transport, bool simulated, std::atomic<bool>& stop,
      Subject subject = Subject::head)
      : settings_(s), transport_(transport), io_(s.robot, io_params(s, subject)), clock_(simulated),
        start_ns_(clock_.now_ns()), stop_(stop), head_(subject == Subject::head) {}

  double time_s() const { return static_cast<double>(clock_.now_ns() - start_ns_) * 1e-9; }
  double stamp_s(std::int64_t ns) const { return static_cast<double>(ns - start_ns_) * 1e-9; }

  /// One cycle: read, then the command (sent when the divider says so: `sent`).
  const loop::HeadState& cycle(const loop::HeadCommand& command, bool& sent) {
    const std::int64_t t = clock_.tick(static_cast<std::int64_t>(std::llround(1e9 / kIdentifyRateHz)));
    transport_.advance_to(t);
    const auto& head = io_.read(transport_, t);
    sent = io_.write(transport_, command, t);
    ++cycles_;
    if (!stopping_ && stop_.load()) fail("stopped by a signal");
    return head;
  }
  const loop::HeadState& hold() {
    bool sent = false;
    return cycle({}, sent);
  }

  /// Boards in velocity mode, encoders and the gyro streaming.
  void start_up() {
    while (time_s() < kStartTimeoutS) {
      const auto& h = hold();
      if (h.imu_config_failed) {
        fail("the IMU's configuration failed (no answer or an error reply: is the MTx connected?)");
      }
      if (h.any_board_failed()) fail("a head board did not enter velocity mode (retries used up)");
      if (h.all_boards_streaming() && h.encoders_fresh && (!head_ || (h.imu_configured && h.imu_fresh))) return;
    }
    const auto& h = io_.state();
    if (head_ && (!h.imu_configured || !h.imu_fresh)) {
      fail(fmt::format("no gyro sample from the IMU within {:.0f} s (is the MTx connected?)", kStartTimeoutS));
    }
    fail(fmt::format("the head boards or encoders did not come up within {:.0f} s", kStartTimeoutS));
  }

  /// Every safety condition of a cycle of the excitation of head joint `moving` (-1: none; the
  /// torso must be still only while the head is identified).
  void check(const loop::HeadState& h, int moving, const std::array<double, kNumJoints>& q0,
             double lo, double hi) {
    if (h.bus_off) fail("CAN bus-off");
    if (!h.encoders_fresh) fail("stale encoders");
    if (head_ && !h.imu_fresh) fail("the IMU went stale");
    if (!h.all_boards_streaming()) fail("a head board left velocity mode");
    for (int i = 0; i < kNumJoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (h.joints.fault[k] != 0) fail(fmt::format("board fault on joint {}", i));
      const double d = h.joints.q_deg[k] * kDeg - q0[k];
      const int head = i - kNumTorsoJoints;
      if (head_ && head < 0 && std::abs(d) > kTorsoStillRad) fail("the torso moved: identify needs it still");
      if (head >= 0 && head != moving && std::abs(d) > kHeldSlackRad) {
        fail(fmt::format("{} drifted {:.1f} deg while held", kHeadJointNames[static_cast<std::size_t>(head)], d / kDeg));
      }
      if (head >= 0 && head == moving && (d < lo - kWindowSlackRad || d > hi + kWindowSlackRad)) {
        fail(fmt::format("{} left its window ({:.1f} deg from the start)", kHeadJointNames[static_cast<std::size_t>(head)], d / kDeg));
      }
    }
  }

  /// Zero references, then VELOCITY_MOVE 0 and position mode for every head joint.
  void safe_stop() {
    bool sent = false;
    for (int i = 0; i < 3 * kIdentifyCommandDivider; ++i) cycle({}, sent);
    for (bool more = true; more;) {
      transport_.advance_to(clock_.tick(kShutdownSpacingNs));
      more = io_.shutdown_step(transport_);
    }
  }

  [[noreturn]] void fail(const std::string& why) {
    if (!stopping_) {
      stopping_ = true;
      safe_stop();
    }
    throw IdentifyRefused(why + "; velocity references zero, head boards in position mode");
  }

  /// Whether the next cycle's command goes out (HeadIo sends every kIdentifyCommandDivider-th).
  bool next_cycle_sends() const { return cycles_ % kIdentifyCommandDivider == 0; }
  const Settings& settings() const { return settings_; }

 private:
  const Settings& settings_;
  loop::Transport& transport_;
  loop::HeadIo io_;
  Clock clock_;
  std::int64_t start_ns_;
  std::atomic<bool>& stop_;
  bool head_;  ///< Subject::head: the gyro needed, the torso still
  std::uint64_t cycles_ = 0;
  bool stopping_ = false;
};

struct Pose {
  std::array<double, kNumJoints> q{};                    ///< rad, robot-part order
  std::array<Eigen::Vector3d, 3> neck_axis_S{};          ///< unit neck axes in the gyro's frame
};

/// Still for kStillS; the pose and the neck's axes in the sensor frame (constant while one neck
/// joint moves: the IMU rides after it).
Pose hold_still(Run& run) {
  Pose pose;
  const auto& first = run.hold();
  for (int i = 0; i < kNumJoints; ++i) pose.q[static_cast<std::size_t>(i)] = first.joints.q_deg[static_cast<std::size_t>(i)] * kDeg;
  const double until = run.time_s() + kStillS;
  while (run.time_s() < until) run.check(run.hold(), -1, pose.q, 0.0, 0.0);
  kin::JointVector q;
  for (int i = 0; i < kNumJoints; ++i) q(i) = pose.q[static_cast<std::size_t>(i)];
  kin::HeadKinematicsData data;
  kin::compute(run.settings().robot, q, data);
  for (int j = 0; j < 3; ++j) {
    pose.neck_axis_S[static_cast<std::size_t>(j)] =
        data.R_root_imu.transpose() * data.J_TN.block<3, 1>(3, kNumTorsoJoints + j).normalized();
  }
  return pose;
}

/// The room head joint i has around the pose: +-5 deg inside its limits less kLimitMarginRad
/// (vergence above the stabilizer's floor).
std::pair<double, double> window(const Settings& s, const Pose& pose, int i) {
  const auto& joint = s.robot.joint(static_cast<Joint>(part_index(i)));
  const double q0 = pose.q[part_index(i)];
  double lo_abs = joint.min_deg * kDeg + kLimitMarginRad;
  if (static_cast<Joint>(part_index(i)) == Joint::eyes_vergence) {
    lo_abs = std::max(lo_abs, s.controller.stabilization.limits.vergence_min);
  }
  const double hi_abs = joint.max_deg * kDeg - kLimitMarginRad;
  const double lo = std::max(-kExcursionRad, lo_abs - q0);
  const double hi = std::min(kExcursionRad, hi_abs - q0);
  if (lo > 0.0 || hi < 0.0 || hi - lo < kMinWindowRad) {
    throw IdentifyRefused(fmt::format(
        "the head is not in a safe pose: {} at {:.1f} deg needs {:.0f} deg of room inside "
        "[{:.1f}, {:.1f}] deg (its limits less {:.0f} deg)", kHeadJointNames[static_cast<std::size_t>(i)],
        q0 / kDeg, kMinWindowRad / kDeg, lo_abs / kDeg, hi_abs / kDeg, kLimitMarginRad / kDeg));
  }
  return {lo, hi};
}

/// Head joint i excited, everything recorded.
ident::JointRecord excite(Run& run, const Pose& pose, int i, double lo, double hi) {
  const auto& lim = run.settings().controller.stabilization.limits;
  const double speed = i < 3 ? lim.neck_max_velocity(i) : lim.eye_max_velocity(i - 3);
  const double period_s = kIdentifyCommandDivider / kIdentifyRateHz;
  const auto plan = ident::design_excitation({speed, lo, hi, period_s});
  while (!run.next_cycle_sends()) run.check(run.hold(), i, pose.q, lo, hi);
  ident::JointRecord r;
  const std::size_t part = part_index(i);
  std::int64_t last_stamp = loop::kNever;
  std::vector<std::pair<double, Eigen::Vector3d>> gyro;
  const auto sends = static_cast<std::size_t>(std::ceil(plan.duration_s / period_s));
  r.command.reserve(sends);
  r.position.reserve(sends + 1);
  gyro.reserve(sends);
  loop::HeadCommand command;
  double& v = i < 3 ? command.q_N_dot(i) : command.q_E_dot(i - 3);
  for (std::size_t k = 0; k < sends;) {
    // The plan's value in the middle of the k-th command period: the sends follow the plan's
    // grid whatever the jitter of their times.
    if (run.next_cycle_sends()) v = plan.velocity_at((static_cast<double>(k) + 0.5) * period_s);
    bool sent = false;
    const auto& h = run.cycle(command, sent);
    run.check(h, i, pose.q, lo, hi);
    if (sent) {
      if (k == 0) r.t_begin_s = run.time_s();
      r.command.push_back({run.time_s(), v});
      ++k;
    }
    if (h.joints.q_stamp_ns[part] != last_stamp) {
      last_stamp = h.joints.q_stamp_ns[part];
      r.position.push_back({run.stamp_s(last_stamp), h.joints.q_deg[part] * kDeg});
    }
    if (h.new_gyro_samples > 0) gyro.emplace_back(run.stamp_s(h.w_S_stamp_ns), h.w_S);
  }
  const double t0 = r.t_begin_s;
  r.t_end_s = run.time_s();
  // The record starts at the first command (the joint at rest since the previous one's tail).
  std::erase_if(r.position, [&](const ident::TimedValue& p) { return p.t_s < t0; });
  if (i >= 3) return r;
  // The gyro along the joint's axis, less its mean during the lead rest (the bias).
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& [t, w] : gyro) {
    if (t < t0 + ident::kLeadRestS) {
      bias += w;
      ++n;
    }
  }
  if (n > 0) bias /= n;
  const Eigen::Vector3d& axis = pose.neck_axis_S[static_cast<std::size_t>(i)];
  for (const auto& [t, w] : gyro) {
    if (t >= t0) r.gyro_rate.push_back({t, axis.dot(w - bias)});
  }
  return r;
}

ident::Estimate combine_axes(const IdentifyReport& r, int first, ident::Estimate ident::JointIdentification::*member) {
  std::vector<ident::Estimate> e;
  for (int i = first; i < first + 3; ++i) e.push_back(r.joints[static_cast<std::size_t>(i)].*member);
  return ident::combine(e);
}

/// Where the three axes' values spread more than 10 % (1 ms for the delay) and more than their
/// confidence: the controller's one model per group is then a compromise.
void find_differing_axes(IdentifyReport& r) {
  struct Check {
    const char* name;
    ident::Estimate ident::JointIdentification::*member;
    bool absolute;
  };
  static constexpr std::array<Check, 4> kChecks{{{"gain", &ident::JointIdentification::gain, false},
                                                 {"natural period", &ident::JointIdentification::natural_period_s, false},
                                                 {"damping", &ident::JointIdentification::damping, false},
                                                 {"dead time", &ident::JointIdentification::dead_time_s, true}}};
  for (int group = 0; group < 2; ++group) {
    for (const auto& c : kChecks) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo, hw = 0.0;
      for (int i = 3 * group; i < 3 * group + 3; ++i) {
        const auto& e = r.joints[static_cast<std::size_t>(i)].*c.member;
        lo = std::min(lo, e.value);
        hi = std::max(hi, e.value);
        hw = std::max(hw, e.half_width_95);
      }
      const double tolerance = c.absolute ? 0.001 : 0.1 * std::abs(0.5 * (lo + hi));
      if (hi - lo > std::max(tolerance, 2.0 * hw)) {
        r.axes_differ.push_back(fmt::format("{} {}", group == 0 ? "neck" : "eyes", c.name));
      }
    }
  }
}

/// A settings key identify writes: its estimate and the factor from SI to the key's unit.
struct ModelKey {
  const char* key;
  const ident::Estimate* estimate;
  double scale;
};

/// The [estimation] keys of the model file, in the order written and printed.
std::array<ModelKey, 9> model_keys(const IdentifyReport& r) {
  return {{{"model_neck_gain", &r.neck_gain, 1.0},
           {"model_neck_natural_period_ms", &r.neck_natural_period_s, 1e3},
           {"model_neck_damping", &r.neck_damping, 1.0},
           {"model_neck_dead_time_ms", &r.neck_dead_time_s, 1e3},
           {"model_eye_gain", &r.eye_gain, 1.0},
           {"model_eye_natural_period_ms", &r.eye_natural_period_s, 1e3},
           {"model_eye_damping", &r.eye_damping, 1.0},
           {"model_eye_dead_time_ms", &r.eye_dead_time_s, 1e3},
           {"model_sensing_latency_ms", &r.sensing_latency_s, 1e3}}};
}

/// The written model must be known far better than the 10 % its use needs.
void check_model(IdentifyReport& r) {
  constexpr double kMaxRelative = 0.05;
  constexpr double kMaxDelayS = 0.0015;
  const std::array<std::pair<const char*, const ident::Estimate*>, 6> relative{{
      {"model_neck_gain", &r.neck_gain}, {"model_neck_natural_period_ms", &r.neck_natural_period_s},
      {"model_neck_damping", &r.neck_damping}, {"model_eye_gain", &r.eye_gain},
      {"model_eye_natural_period_ms", &r.eye_natural_period_s}, {"model_eye_damping", &r.eye_damping}}};
  for (const auto& [key, e] : relative) {
    if (e->half_width_95 > kMaxRelative * std::abs(e->value)) {
      r.distrust.push_back(fmt::format("{} is not known to {:.0f} % (+- {:.1f} %)", key, 100 * kMaxRelative,
                                       100 * e->half_width_95 / std::abs(e->value)));
    }
  }
  const std::array<std::pair<const char*, const ident::Estimate*>, 3> delays{{
      {"model_neck_dead_time_ms", &r.neck_dead_time_s}, {"model_eye_dead_time_ms", &r.eye_dead_time_s},
      {"model_sensing_latency_ms", &r.sensing_latency_s}}};
  for (const auto& [key, e] : delays) {
    if (e->half_width_95 > kMaxDelayS) {
      r.distrust.push_back(fmt::format("{} is not known to {:.1f} ms (+- {:.1f} ms)", key, 1e3 * kMaxDelayS,
                                       1e3 * e->half_width_95));
    }
  }
}

void assemble_model(IdentifyReport& r) {
  using J = ident::JointIdentification;
  r.neck_gain = combine_axes(r, 0, &J::gain);
  r.neck_natural_period_s = combine_axes(r, 0, &J::natural_period_s);
  r.neck_damping = combine_axes(r, 0, &J::damping);
  r.neck_dead_time_s = combine_axes(r, 0, &J::dead_time_s);
  // The joint's own dead time: the fit's delay less the boards' cycle, never below 0 (a plant
  // with none fits just under the cycle, and the settings refuse a negative dead time).
  r.neck_dead_time_s.value = std::max(0.0, r.neck_dead_time_s.value - kBoardCycleS);
  r.eye_gain = combine_axes(r, 3, &J::gain);
  r.eye_natural_period_s = combine_axes(r, 3, &J::natural_period_s);
  r.eye_damping = combine_axes(r, 3, &J::damping);
  r.eye_dead_time_s = combine_axes(r, 3, &J::dead_time_s);
  r.eye_dead_time_s.value = std::max(0.0, r.eye_dead_time_s.value - kBoardCycleS);
  std::vector<ident::Estimate> lags;
  for (int i = 0; i < 3; ++i) {
    const auto& l = *r.joints[static_cast<std::size_t>(i)].latency;
    lags.push_back({l.lag_s, l.half_width_95_s});
  }
  // The gyro's stamps are the loop's reads, on average half a period after the bytes arrived.
  r.sensing_latency_s = ident::combine(lags);
  r.sensing_latency_s.value += kBoardCycleS - 0.5 / kIdentifyRateHz;
}

std::string fit_table(const ident::ResponseFit& f) {
  const auto& p = f.params;
  const auto& h = f.half_width_95;
  return fmt::format(
      "{{ gain = {:.4f}, gain_95 = {:.4f}, natural_period_ms = {:.3f}, natural_period_ms_95 = {:.3f}, "
      "damping = {:.4f}, damping_95 = {:.4f}, delay_ms = {:.3f}, delay_ms_95 = {:.3f}, "
      "relative_residual = {:.4f}, samples = {} }}",
      p.gain, h.gain, 1e3 * p.natural_period_s, 1e3 * h.natural_period_s, p.damping, h.damping,
      1e3 * p.dead_time_s, 1e3 * h.dead_time_s, f.relative_residual(), f.samples);
}

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void check_bus_load(const Settings& settings) {
  const auto load = loop::bus_load(settings.robot, kIdentifyRateHz / kIdentifyCommandDivider, kNumHeadJoints);
  if (load.fraction > settings.max_bus_load) {
    throw IdentifyRefused(fmt::format("identify's {:.0f} Hz commands would load the CAN bus {:.0f} % (can.max_bus_load {:.0f} %)",
                                      kIdentifyRateHz / kIdentifyCommandDivider, 100 * load.fraction,
                                      100 * settings.max_bus_load));
  }
}

/// The torso moved by its own host for duration_s while the head is held at zero velocity: each
/// torso joint's sniffed commands (the one in force at the start included) and its encoders.
std::array<ident::TorsoRecord, kNumTorsoJoints> record_torso(Run& run, double duration_s) {
  std::array<double, kNumJoints> q0{};
  const auto& first = run.hold();
  for (std::size_t i = 0; i < q0.size(); ++i) q0[i] = first.joints.q_deg[i] * kDeg;
  std::array<ident::TorsoRecord, kNumTorsoJoints> records;
  std::array<std::int64_t, kNumTorsoJoints> command_stamp, position_stamp;
  command_stamp.fill(loop::kNever);
  position_stamp.fill(loop::kNever);
  const double t0 = run.time_s();
  double last_command_s = t0;
  while (run.time_s() < t0 + duration_s) {
    const auto& h = run.hold();
    run.check(h, -1, q0, 0.0, 0.0);
    for (std::size_t k = 0; k < records.size(); ++k) {
      auto& r = records[k];
      if (h.joints.torso_cmd_stamp_ns[k] != command_stamp[k]) {
        command_stamp[k] = h.joints.torso_cmd_stamp_ns[k];
        r.command.push_back({run.stamp_s(command_stamp[k]), h.joints.torso_cmd_deg_s[k] * kDeg,
                             h.joints.torso_cmd_accel_deg_s2[k] * kDeg});
        last_command_s = run.time_s();
      }
      if (h.joints.q_stamp_ns[k] != position_stamp[k]) {
        position_stamp[k] = h.joints.q_stamp_ns[k];
        if (run.stamp_s(position_stamp[k]) >= t0) r.position.push_back({run.stamp_s(position_stamp[k]), h.joints.q_deg[k] * kDeg});
      }
    }
    if (run.time_s() - last_command_s > kTorsoSilentS) {
      run.fail(fmt::format("no VELOCITY_MOVE to the torso for {:.0f} s (is the torso's host running, in "
                           "velocity control?)", kTorsoSilentS));
    }
  }
  for (auto& r : records) {
    r.t_begin_s = t0;
    r.t_end_s = run.time_s();
  }
  return records;
}

/// The torso joints' fits combined, and whether the result can be written.
void assemble_torso_model(TorsoIdentifyReport& r) {
  constexpr double kMaxRelative = 0.05;
  std::vector<ident::Estimate> tau, delay, gain;
  std::vector<std::string> idle;
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    const auto& j = r.joints[k];
    const std::string joint_name(name(static_cast<Joint>(k)));
    if (!j.excited) {
      idle.push_back(fmt::format("{} {} command steps of >= {:.0f} deg/s ({} needed)", joint_name, j.command_steps,
                                 ident::kMinStepRadS / kDeg, ident::kMinSteps));
      continue;
    }
    for (auto& why : ident::distrust(joint_name, j, {})) r.distrust.push_back(std::move(why));
    tau.push_back({j.fit.params.time_constant_s, j.fit.half_width_95.time_constant_s});
    delay.push_back({j.fit.params.dead_time_s, j.fit.half_width_95.dead_time_s});
    gain.push_back({j.fit.params.gain, j.fit.half_width_95.gain});
  }
  if (tau.empty()) {
    r.distrust.push_back(fmt::format("the torso did not move enough to excite it in {:.0f} s: {}", r.duration_s,
                                     fmt::join(idle, ", ")));
    return;
  }
  for (const auto& i : idle) r.left_out.push_back(i);
  r.time_constant_s = ident::combine(tau);
  r.dead_time_s = ident::combine(delay);
  r.gain = ident::combine(gain);
  if (r.time_constant_s.half_width_95 > kMaxRelative * r.time_constant_s.value) {
    r.distrust.push_back(fmt::format("model_torso_time_constant_s is not known to {:.0f} % (+- {:.1f} %)",
                                     100 * kMaxRelative, 100 * r.time_constant_s.half_width_95 / r.time_constant_s.value));
  }
}

/// The output's header comment and its `include` of the settings file (so the result is itself
/// a complete settings file).
std::string file_head(const Settings& settings, const std::filesystem::path& out, std::string_view comment) {
  const auto base = std::filesystem::absolute(settings.file).lexically_normal();
  const auto dir = std::filesystem::absolute(out).parent_path();
  // Relative when the settings file is beside or below the output, else absolute.
  const std::string relative = base.lexically_relative(dir).string();
  const std::string include = relative.empty() || relative.starts_with("..") ? base.string() : relative;
  return fmt::format("{}include = {}\n\n[estimation]\n", comment, toml_string(include));
}

/// The configured transport for a run on `subject`: the simulated torso host off for the head,
/// moving the torso (Exp A's waypoints) for the torso.
std::unique_ptr<loop::Transport> transport_for(Settings& s, Subject subject) {
  s.sim.torso_motion = subject == Subject::head ? "none" : "exp_a";
  return make_transport(s, s.transport == TransportKind::sim ? 0 : hal::monotonic_ns());
}

void write_file(const std::filesystem::path& out, const std::string& text) {
  std::ofstream file(out);
  file << text;
  if (!file) throw IdentifyRefused(fmt::format("cannot write {}: {}", out.string(), std::strerror(errno)));
}

}  // namespace

IdentifyReport identify(const Settings& settings, loop::Transport& transport, bool simulated_time,
                        std::atomic<bool>& stop) {
  check_bus_load(settings);
  Run run(settings, transport, simulated_time, stop);
  run.start_up();
  const Pose pose = hold_still(run);
  std::array<std::pair<double, double>, kNumHeadJoints> windows{};
  for (int i = 0; i < kNumHeadJoints; ++i) {
    try {
      windows[static_cast<std::size_t>(i)] = window(settings, pose, i);
    } catch (const IdentifyRefused& e) {
      run.fail(e.what());
    }
  }
  std::array<ident::JointRecord, kNumHeadJoints> records;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto [lo, hi] = windows[static_cast<std::size_t>(i)];
    records[static_cast<std::size_t>(i)] = excite(run, pose, i, lo, hi);
  }
  run.safe_stop();

  const auto& m = settings.controller.estimation.model;
  const ident::ResponseParams neck{m.neck_gain, m.neck_natural_period_s, m.neck_damping,
                                   m.neck_dead_time_s + kBoardCycleS};
  const ident::ResponseParams eyes{1.0, m.eye_natural_period_s, m.eye_damping, m.eye_dead_time_s + kBoardCycleS};
  IdentifyReport report;
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    report.joints[k] = ident::identify_joint(records[k], i < 3 ? neck : eyes);
    for (auto& why : ident::distrust(std::string(kHeadJointNames[k]), report.joints[k], {})) {
      report.distrust.push_back(std::move(why));
    }
  }
  assemble_model(report);
  check_model(report);
  find_differing_axes(report);
  return report;
}

IdentifyReport identify_to_file(const Settings& settings, const std::filesystem::path& out,
                                std::atomic<bool>& stop) {
  Settings s = settings;
  const auto transport = transport_for(s, Subject::head);
  IdentifyReport report = identify(s, *transport, s.transport == TransportKind::sim, stop);
  if (report.distrust.empty()) write_file(out, model_toml(settings, report, out));
  return report;
}

TorsoIdentifyReport identify_torso(const Settings& settings, loop::Transport& transport, bool simulated_time,
                                   double duration_s, std::atomic<bool>& stop) {
  check_bus_load(settings);
  Run run(settings, transport, simulated_time, stop, Subject::torso);
  run.start_up();
  auto records = record_torso(run, duration_s);
  run.safe_stop();
  TorsoIdentifyReport report;
  report.duration_s = duration_s;
  const ident::TorsoParams start{1.0, settings.controller.estimation.model.torso_time_constant_s, kBoardCycleS};
  for (std::size_t k = 0; k < records.size(); ++k) {
    try {
      report.joints[k] = ident::identify_torso_joint(std::move(records[k]), start);
    } catch (const std::invalid_argument& e) {
      throw IdentifyRefused(fmt::format("{}: {}", name(static_cast<Joint>(k)), e.what()));
    }
  }
  assemble_torso_model(report);
  return report;
}

TorsoIdentifyReport identify_torso_to_file(const Settings& settings, const std::filesystem::path& out,
                                           double duration_s, std::atomic<bool>& stop) {
  Settings s = settings;
  const auto transport = transport_for(s, Subject::torso);
  TorsoIdentifyReport report = identify_torso(s, *transport, s.transport == TransportKind::sim, duration_s, stop);
  if (report.distrust.empty()) write_file(out, torso_model_toml(settings, report, out));
  return report;
}

std::string model_toml(const Settings& settings, const IdentifyReport& r, const std::filesystem::path& out) {
  std::string s = file_head(settings, out, fmt::format(
      "# Written by `gazestab identify --config {}`: the head's joint responses and the gyro's\n"
      "# sensing latency as measured. The [estimation] keys are the settings' own (paste them into a\n"
      "# settings file, or run with this file: it includes the one it was measured with);\n"
      "# [identification] is the record of the fits (95 % half-widths, residuals, each axis), which\n"
      "# the settings loader skips.\n", settings.file.string()));
  for (const ModelKey& k : model_keys(r)) s += fmt::format("{} = {:.4f}\n", k.key, k.scale * k.estimate->value);
  s += "\n[identification]\n";
  for (const ModelKey& k : model_keys(r)) {
    s += fmt::format("{}_95 = {:.4f}\n", k.key, k.scale * k.estimate->half_width_95);
  }
  s += "axes_differ = [";
  for (std::size_t i = 0; i < r.axes_differ.size(); ++i) s += (i ? ", " : "") + toml_string(r.axes_differ[i]);
  s += "]\n";
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto& j = r.joints[static_cast<std::size_t>(i)];
    s += fmt::format("\n[identification.{}]\n", kHeadJointNames[static_cast<std::size_t>(i)]);
    s += fmt::format("# delays: from the command's send time (board cycle included), to the encoders / the gyro\n");
    s += fmt::format("encoders = {}\n", fit_table(j.encoders));
    if (j.gyro) s += fmt::format("gyro = {}\n", fit_table(*j.gyro));
    if (j.latency) {
      s += fmt::format("gyro_latency_ms = {:.3f}\ngyro_latency_ms_95 = {:.3f}\n", 1e3 * j.latency->lag_s,
                       1e3 * j.latency->half_width_95_s);
    }
    s += fmt::format("travel_ratio = {:.4f}\n", j.measured_travel / j.commanded_travel);
  }
  return s;
}

std::string describe(const IdentifyReport& r) {
  std::string s = "joint          fit       K        Tw ms    zeta     delay ms  residual\n";
  auto line = [&](std::string_view name, const char* what, const ident::ResponseFit& f) {
    s += fmt::format("{:<14} {:<8} {:7.4f}  {:7.2f}  {:7.4f}  {:7.2f}   {:5.1f} %\n", name, what, f.params.gain,
                     1e3 * f.params.natural_period_s, f.params.damping, 1e3 * f.params.dead_time_s,
                     100 * f.relative_residual());
  };
  for (int i = 0; i < kNumHeadJoints; ++i) {
    const auto& j = r.joints[static_cast<std::size_t>(i)];
    const auto name = kHeadJointNames[static_cast<std::size_t>(i)];
    line(name, "encoders", j.encoders);
    if (j.gyro) line(name, "gyro", *j.gyro);
    if (j.latency) {
      s += fmt::format("{:<14} gyro latency {:.2f} +- {:.2f} ms (correlation {:.3f})\n", name,
                       1e3 * j.latency->lag_s, 1e3 * j.latency->half_width_95_s, j.latency->correlation);
    }
  }
  for (const ModelKey& k : model_keys(r)) {
    s += fmt::format("{:<30} {:9.4f} +- {:.4f}\n", k.key, k.scale * k.estimate->value,
                     k.scale * k.estimate->half_width_95);
  }
  for (const auto& a : r.axes_differ) s += fmt::format("warning: the axes differ in {} (one model per group)\n", a);
  return s;
}

std::string torso_model_toml(const Settings& settings, const TorsoIdentifyReport& r,
                             const std::filesystem::path& out) {
  std::string s = file_head(settings, out, fmt::format(
      "# Written by `gazestab identify --torso --config {}`: the torso's response to the\n"
      "# VELOCITY_MOVEs its own host sent ({:.0f} s recorded; the boards' ramp, then first order), as\n"
      "# measured. The [estimation] key is the settings' own (paste it into a settings file, or run\n"
      "# with this file: it includes the one it was measured with); [identification] is the record of\n"
      "# the fits (95 % half-widths, residuals, each torso joint), which the settings loader skips.\n",
      settings.file.string(), r.duration_s));
  s += fmt::format("model_torso_time_constant_s = {:.5f}\n\n[identification]\n", r.time_constant_s.value);
  s += fmt::format("model_torso_time_constant_s_95 = {:.5f}\n", r.time_constant_s.half_width_95);
  s += fmt::format("# from a command's receive time to the boards' ramp (the boards' cycle included)\n");
  s += fmt::format("torso_delay_ms = {:.3f}\ntorso_delay_ms_95 = {:.3f}\n", 1e3 * r.dead_time_s.value,
                   1e3 * r.dead_time_s.half_width_95);
  s += fmt::format("torso_gain = {:.4f}\ntorso_gain_95 = {:.4f}\n", r.gain.value, r.gain.half_width_95);
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    const auto& j = r.joints[k];
    s += fmt::format("\n[identification.{}]\nexcited = {}\ncommand_steps = {}\n", name(static_cast<Joint>(k)),
                     j.excited, j.command_steps);
    if (!j.excited) continue;
    const auto& p = j.fit.params;
    const auto& h = j.fit.half_width_95;
    s += fmt::format(
        "encoders = {{ gain = {:.4f}, gain_95 = {:.4f}, time_constant_ms = {:.3f}, time_constant_ms_95 = {:.3f}, "
        "delay_ms = {:.3f}, delay_ms_95 = {:.3f}, relative_residual = {:.4f}, samples = {} }}\n",
        p.gain, h.gain, 1e3 * p.time_constant_s, 1e3 * h.time_constant_s, 1e3 * p.dead_time_s, 1e3 * h.dead_time_s,
        j.fit.relative_residual(), j.fit.samples);
    s += fmt::format("travel_ratio = {:.4f}\n", j.measured_travel / j.commanded_travel);
  }
  return s;
}

std::string describe(const TorsoIdentifyReport& r) {
  std::string s = "joint          steps  K        tau ms   delay ms  residual\n";
  for (std::size_t k = 0; k < r.joints.size(); ++k) {
    const auto& j = r.joints[k];
    if (!j.excited) {
      s += fmt::format("{:<14} {:5}  not excited\n", name(static_cast<Joint>(k)), j.command_steps);
      continue;
    }
    const auto& f = j.fit;
    s += fmt::format("{:<14} {:5}  {:7.4f}  {:7.2f}  {:7.2f}   {:5.2f} %\n", name(static_cast<Joint>(k)), j.command_steps,
                     f.params.gain, 1e3 * f.params.time_constant_s, 1e3 * f.params.dead_time_s,
                     100 * f.relative_residual());
  }
  s += fmt::format("model_torso_time_constant_s    {:9.4f} +- {:.4f}\n", r.time_constant_s.value,
                   r.time_constant_s.half_width_95);
  s += fmt::format("torso delay ms                 {:9.3f} +- {:.3f}\n", 1e3 * r.dead_time_s.value,
                   1e3 * r.dead_time_s.half_width_95);
  for (const auto& l : r.left_out) s += fmt::format("left out: {}\n", l);
  return s;
}

}  // namespace gazestab::app
