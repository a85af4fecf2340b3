#include "app/settings_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "app/settings_paths.hpp"
#include "config/toml_reader.hpp"

namespace gazestab::app::schema {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kMs = 1'000'000;

// ---- Row builders (required unless wrapped in optional()) -------------------------------------

/// What every row has: its key, its type, its line of description and what it sets.
Row row(std::string_view key, Type type, std::string_view description, Setter set) {
  Row r;
  r.key = key;
  r.type = type;
  r.description = description;
  r.set = set;
  return r;
}

Row number(std::string_view key, std::string_view unit, double min, double max,
           std::string_view description, Setter set) {
  Row r = row(key, Type::number, description, set);
  r.unit = unit;
  r.min = min;
  r.max = max;
  return r;
}

Row integer(std::string_view key, std::string_view unit, std::int64_t min, std::int64_t max,
            std::string_view description, Setter set, Format format = Format::decimal) {
  Row r = row(key, Type::integer, description, set);
  r.unit = unit;
  r.imin = min;
  r.imax = max;
  r.format = format;
  return r;
}

Row boolean(std::string_view key, bool fallback, std::string_view description, Setter set) {
  Row r = row(key, Type::boolean, description, set);
  r.required = false;
  r.fallback.boolean = fallback;
  return r;
}

Row text(std::string_view key, std::string_view description, Setter set) {
  return row(key, Type::string, description, set);
}

Row choice(std::string_view key, std::span<const std::string_view> names,
           std::string_view description, Setter set) {
  Row r = row(key, Type::choice, description, set);
  r.choices = names;
  return r;
}

/// An optional number row: `fallback` when the file leaves it out.
Row with_default(Row r, double fallback) {
  r.required = false;
  r.fallback.number = fallback;
  r.fallback.integer = static_cast<std::int64_t>(fallback);  // an integer row's default
  return r;
}

/// An optional integer row: `fallback` when the file leaves it out.
Row with_default(Row r, std::int64_t fallback) {
  r.required = false;
  r.fallback.integer = fallback;
  return r;
}

/// A number row that also takes one of `words` (its default the first of them).
Row or_words(Row r, std::span<const std::string_view> words) {
  r.choices = words;
  r.required = false;
  r.fallback.text = std::string(words.front());
  return r;
}

/// An optional text row, "" when the file leaves it out.
Row optional_text(Row r) {
  r.required = false;
  r.fallback.text.clear();
  return r;
}

Row with_note(Row r, std::string_view note) {
  r.note = note;
  return r;
}

template <typename E>
E as(const Value& v) {
  return static_cast<E>(v.choice);
}

constexpr std::array<std::string_view, 1> kRandomWord{"random"};
constexpr std::array<std::string_view, 1> kFixationPointWord{"fixation_point"};
constexpr std::array<std::string_view, 1> kSharedWord{"shared"};

/// A per-source filter key's value: NaN for "shared" (the estimator takes the shared key's).
double shared_or(const Value& v) { return v.text.empty() ? v.number : std::numeric_limits<double>::quiet_NaN(); }

/// The four rows of a second-order joint of the simulated plant ([sim.plant] neck_*, eye_*):
/// `keys` = gain, natural period, damping, dead time; defaults the head's documented response.
template <sim::JointDynamics SimPlantSettings::*J>
void add_joint_plant_rows(std::vector<Row>& rows, const std::array<std::string_view, 4>& keys,
                          const SecondOrderResponse& nominal) {
  rows.push_back(with_default(
      number(keys[0], "", 0.2, 3.0, "K e^{-Td s}/(Tw^2 s^2 + 2 zeta Tw s + 1): K",
             [](Settings& s, const Value& v) { (s.sim.plant.*J).gain = v.number; }),
      nominal.gain));
  rows.push_back(with_default(
      number(keys[1], "ms", 1.0, 100.0, "... Tw",
             [](Settings& s, const Value& v) { (s.sim.plant.*J).Tw_s = v.number / 1000.0; }),
      nominal.natural_period_s * 1000.0));
  rows.push_back(with_default(
      number(keys[2], "", 0.05, 3.0, "... zeta",
             [](Settings& s, const Value& v) { (s.sim.plant.*J).zeta = v.number; }),
      nominal.damping));
  rows.push_back(with_default(
      number(keys[3], "ms", 0.0, 64.0, "... Td",
             [](Settings& s, const Value& v) { (s.sim.plant.*J).dead_time_s = v.number / 1000.0; }),
      nominal.dead_time_s * 1000.0));
}

std::vector<Row> sim_plant_rows() {
  std::vector<Row> rows;
  add_joint_plant_rows<&SimPlantSettings::neck>(
      rows, {"neck_gain", "neck_natural_period_ms", "neck_damping", "neck_dead_time_ms"}, kNeckResponse);
  add_joint_plant_rows<&SimPlantSettings::eyes>(
      rows, {"eye_gain", "eye_natural_period_ms", "eye_damping", "eye_dead_time_ms"}, kEyeResponse);
  rows.push_back(with_default(
      number("torso_time_constant_ms", "ms", 1.0, 500.0, "torso velocity response, first order",
             [](Settings& s, const Value& v) { s.sim.plant.torso.tau_s = v.number / 1000.0; }),
      kTorsoResponseTimeConstantS * 1000.0));
  rows.push_back(with_default(
      number("imu_extra_latency_ms", "ms", 0.0, 100.0,
             "transport delay after the MTx (a USB-serial converter's latency timer, FTDI's default 16)",
             [](Settings& s, const Value& v) { s.sim.plant.imu_extra_latency_s = v.number / 1000.0; }),
      0.0));
  rows.push_back(or_words(
      number("imu_sample_phase", "ms", 0.0, 10.0,
             "the MTx's sample grid after GoToMeasurement: random per seed, or this offset (below one sample period)",
             [](Settings& s, const Value& v) {
               s.sim.plant.imu_sample_phase_s.reset();
               if (v.text.empty()) s.sim.plant.imu_sample_phase_s = v.number / 1000.0;
             }),
      kRandomWord));
  return rows;
}

// ---- The tables -------------------------------------------------------------------------------

std::vector<Section> make_sections() {
  std::vector<Section> out;
  out.push_back(Section{"", "", {
      text("robot", "robot description, relative to the file that names it (else to /etc/gazestab)",
           [](Settings& s, const Value& v) { s.robot_file = robot_description_file(v.origin, v.text); }),
      choice("transport", kTransportNames,
             "hardware: SocketCAN + serial; sim: the in-process simulated head",
             [](Settings& s, const Value& v) { s.transport = as<TransportKind>(v); }),
  }});

  out.push_back(Section{"loop", "", {
      number("rate_hz", "Hz", kMinLoopRateHz, kMaxLoopRateHz, "control loop rate; the original stabilizer ran at 100 Hz",
             [](Settings& s, const Value& v) { s.controller.rate_hz = v.number; }),
      integer("command_divider", "", 1, 100, "VELOCITY_MOVE every N cycles",
              [](Settings& s, const Value& v) { s.controller.command_divider = static_cast<int>(v.integer); }),
      integer("priority", "", 0, 99, "SCHED_FIFO priority of the control thread; 0 = ordinary thread",
              [](Settings& s, const Value& v) { s.rt.priority = static_cast<int>(v.integer); }),
      integer("cpu", "", -1, 1023, "CPU the control thread is pinned to; -1 = any",
              [](Settings& s, const Value& v) { s.rt.cpu = static_cast<int>(v.integer); }),
      boolean("lock_memory", true, "mlockall + heap and stack prefault",
              [](Settings& s, const Value& v) { s.rt.lock_memory = v.boolean; }),
      with_default(integer("max_cpu_latency_us", "us", -1, 10000,
                           "PM QoS CPU latency held while running (/dev/cpu_dma_latency, as cyclictest does): no idle "
                           "state slower to leave; -1 = none",
                           [](Settings& s, const Value& v) { s.rt.max_cpu_latency_us = static_cast<int>(v.integer); }),
                   std::int64_t{0}),
      boolean("require_realtime", true,
              "refuse to start (exit 5, saying why) when SCHED_FIFO or mlockall is refused; false = run on, warned",
              [](Settings& s, const Value& v) { s.rt.require_realtime = v.boolean; }),
  }});

  out.push_back(Section{"can", "", {
      text("iface", "SocketCAN interface, 1 Mbit/s (ip link set can0 type can bitrate 1000000), 1..15 characters",
           [](Settings& s, const Value& v) { s.can_iface = v.text; }),
      integer("board_velocity_timeout_ms", "ms", 10, 2000,
              "SET_VEL_TIMEOUT: the boards stop a joint without fresh VELOCITY_MOVE",
              [](Settings& s, const Value& v) { s.controller.board_velocity_timeout_ms = static_cast<int>(v.integer); }),
      number("command_accel_deg_s2", "deg/s^2", 0.0, 1e6,
             "VELOCITY_MOVE acceleration: the boards must not ramp (1 LSB would take 1.5 s to 10 deg/s on the eyes)",
             [](Settings& s, const Value& v) { s.controller.command_accel_deg_s2 = v.number; }),
      integer("encoder_timeout_ms", "ms", 5, 1000, "older POSITION broadcasts (5 ms period) stop the stabilizer",
              [](Settings& s, const Value& v) { s.controller.encoder_timeout_ns = v.integer * kMs; }),
      integer("torso_command_timeout_ms", "ms", 10, 2000, "older torso VELOCITY_MOVE frames count as zero velocity",
              [](Settings& s, const Value& v) { s.controller.torso_command_timeout_ns = v.integer * kMs; }),
      with_default(number("encoder_limit_margin_deg", "deg", 0.0, 30.0,
                          "a position beyond the joint's limits (robot description) by more is rejected",
                          [](Settings& s, const Value& v) { s.controller.encoders.limit_margin_deg = v.number; }),
                   5.0),
      with_default(number("encoder_jump_factor", "", 1.0, 20.0,
                          "a position away from the last accepted one by more than this x the joint's max_vel_deg_s x the time between them ...",
                          [](Settings& s, const Value& v) { s.controller.encoders.jump_factor = v.number; }),
                   2.0),
      with_default(number("encoder_jump_margin_deg", "deg", 0.0, 30.0, "... + this is rejected",
                          [](Settings& s, const Value& v) { s.controller.encoders.jump_margin_deg = v.number; }),
                   2.0),
      with_default(integer("encoder_reject_count", "", 1, 1000,
                           "a joint whose rejected positions outnumber its accepted ones by this stops the stabilizer",
                           [](Settings& s, const Value& v) { s.controller.encoders.reject_count = static_cast<int>(v.integer); }),
                   std::int64_t{5}),
      with_default(integer("encoder_settle_ms", "ms", 10, 60000,
                           "a jump followed by positions consistent with it this long is accepted (re-zeroed encoder, reset board); an implausible joint is plausible again after this long without a rejected position",
                           [](Settings& s, const Value& v) { s.controller.encoders.settle_ns = v.integer * kMs; }),
                   std::int64_t{500}),
      number("max_bus_load", "", 0.05, 0.5, "refuse a configuration above this CAN bus load (fraction)",
             [](Settings& s, const Value& v) { s.max_bus_load = v.number; }),
  }});

  out.push_back(Section{"can.boards",
                        "The head boards' lifecycle (src/loop/board_lifecycle.hpp): handshake, enable, confirm, re-enable\n"
                        "after a reset, back-off; and the head groups another host commands.", {
      with_default(integer("enable_retries", "", 0, 50, "enable sequences restarted per episode before the axis backs off",
                           [](Settings& s, const Value& v) { s.controller.boards.max_retries = static_cast<int>(v.integer); }),
                   std::int64_t{5}),
      with_default(integer("handshake_timeout_ms", "ms", 10, 2000, "GET_FIRMWARE_VERSION unanswered this long: asked again",
                           [](Settings& s, const Value& v) { s.controller.boards.handshake_timeout_ns = v.integer * kMs; }),
                   std::int64_t{100}),
      with_default(integer("mode_query_delay_ms", "ms", 5, 1000, "GET_CONTROL_MODE this long after SET_CONTROL_MODE without a STATUS",
                           [](Settings& s, const Value& v) { s.controller.boards.mode_query_delay_ns = v.integer * kMs; }),
                   std::int64_t{50}),
      with_default(integer("confirm_timeout_ms", "ms", 20, 5000, "no velocity-mode report this long after SET_CONTROL_MODE: sequence re-sent",
                           [](Settings& s, const Value& v) { s.controller.boards.confirm_timeout_ns = v.integer * kMs; }),
                   std::int64_t{250}),
      with_default(integer("silent_timeout_ms", "ms", 20, 5000, "an axis' broadcasts gone this long: it reset (re-enabled when heard again)",
                           [](Settings& s, const Value& v) { s.controller.boards.silent_timeout_ns = v.integer * kMs; }),
                   std::int64_t{250}),
      with_default(integer("retry_backoff_ms", "ms", 100, 60000, "after an episode's retries, wait this long before the next (if the board is heard)",
                           [](Settings& s, const Value& v) { s.controller.boards.backoff_ns = v.integer * kMs; }),
                   std::int64_t{1000}),
      with_default(integer("retry_backoff_max_ms", "ms", 100, 600000, "the back-off doubles after each failed episode up to this",
                           [](Settings& s, const Value& v) { s.controller.boards.backoff_max_ns = v.integer * kMs; }),
                   std::int64_t{8000}),
      with_default(integer("foreign_command_quiet_ms", "ms", 100, 60000,
                           "a head group another host commanded is left alone until its frames stopped this long",
                           [](Settings& s, const Value& v) { s.controller.foreign_command_quiet_ns = v.integer * kMs; }),
                   std::int64_t{2000}),
      boolean("plausibility", true, "compare each head joint's encoder velocity with our commands through the plant model",
              [](Settings& s, const Value& v) { s.controller.plausibility.enabled = v.boolean; }),
      with_default(number("plausibility_tolerance_deg_s", "deg/s", 0.5, 100.0, "a mismatch is beyond this plus the share below",
                          [](Settings& s, const Value& v) { s.controller.plausibility.tolerance_deg_s = v.number; }),
                   15.0),
      with_default(number("plausibility_tolerance_share", "", 0.0, 0.9, "... times the larger of the measured and the expected velocity",
                          [](Settings& s, const Value& v) { s.controller.plausibility.tolerance_share = v.number; }),
                   0.6),
      with_default(integer("plausibility_window_ms", "ms", 10, 2000, "a mismatch lasting this long zeroes every reference and re-enables the board",
                           [](Settings& s, const Value& v) { s.controller.plausibility.window_s = static_cast<double>(v.integer) * 1e-3; }),
                   std::int64_t{150}),
      with_default(integer("plausibility_filter_ms", "ms", 0, 500, "first-order low-pass on both velocities, time constant",
                           [](Settings& s, const Value& v) { s.controller.plausibility.filter_time_constant_s = static_cast<double>(v.integer) * 1e-3; }),
                   std::int64_t{30}),
      with_default(number("plausibility_limit_margin_deg", "deg", 0.0, 20.0, "not judged this close to a joint limit (the boards stop there)",
                          [](Settings& s, const Value& v) { s.controller.plausibility.limit_margin_deg = v.number; }),
                   2.0),
  }});

  out.push_back(Section{"imu", "", {
      text("port", "the MTx's serial port (USB converters: see docs/deployment.md, FTDI latency)",
           [](Settings& s, const Value& v) { s.imu_port.port = v.text; }),
      integer("baud", "bit/s", 9600, 921600, "serial baud rate",
              [](Settings& s, const Value& v) { s.imu_port.baud = static_cast<int>(v.integer); }),
      integer("stop_bits", "", 1, 2, "1, or 2 for MTx made before 2008",
              [](Settings& s, const Value& v) { s.imu_port.stop_bits = static_cast<int>(v.integer); }),
      boolean("configure", true, "run GoToConfig .. GoToMeasurement at start",
              [](Settings& s, const Value& v) { s.controller.configure_imu = v.boolean; }),
      integer("output_mode", "", 0, 0xFFFF, "SetOutputMode: 0x0002 = calibrated data",
              [](Settings& s, const Value& v) { s.controller.imu.output_mode = static_cast<std::uint16_t>(v.integer); },
              Format::hex4),
      integer("output_settings", "", 0, 0xFFFFFFFF, "SetOutputSettings: 0x00000001 = sample counter, float, acc + gyr + mag",
              [](Settings& s, const Value& v) { s.controller.imu.output_settings = static_cast<std::uint32_t>(v.integer); },
              Format::hex8),
      integer("period", "1/115200 s", 225, 1152, "SetPeriod: 1152 = 100 Hz .. 225 = 512 Hz",
              [](Settings& s, const Value& v) { s.controller.imu.period = static_cast<std::uint16_t>(v.integer); }),
      integer("retries", "", 0, 20, "re-sends per configuration message",
              [](Settings& s, const Value& v) { s.controller.imu.retries = static_cast<unsigned>(v.integer); }),
      integer("config_timeout_ms", "ms", 10, 5000, "per configuration attempt",
              [](Settings& s, const Value& v) { s.controller.imu.timeout_ns = v.integer * kMs; }),
      with_default(number("config_retry_s", "s", 0.1, 600.0,
                          "a failed configuration is started again after this, doubled per failure ...",
                          [](Settings& s, const Value& v) { s.controller.imu.retry_backoff_ns = std::llround(v.number * 1e9); }),
                   1.0),
      with_default(number("config_retry_max_s", "s", 0.1, 3600.0, "... up to this",
                          [](Settings& s, const Value& v) { s.controller.imu.retry_backoff_max_ns = std::llround(v.number * 1e9); }),
                   30.0),
      with_default(number("gyro_range_deg_s", "deg/s", 50.0, 10000.0,
                          "a gyro sample beyond it (or not finite) is rejected; the MTx's range (1200 by default)",
                          [](Settings& s, const Value& v) { s.controller.gyro_range_rad_s = v.number * kDeg; }),
                   1200.0),
      integer("timeout_ms", "ms", 5, 1000, "an older gyro sample is stale (iKinGazeCtrl imu::timeout 0.04 s)",
              [](Settings& s, const Value& v) { s.controller.imu_timeout_ns = v.integer * kMs; }),
  }});

  out.push_back(Section{"estimation", "", {
      choice("source", est::kSourceNames, "the estimate of the fixation point's velocity the stabilizer cancels",
             [](Settings& s, const Value& v) { s.controller.estimation.source = as<est::Source>(v); }),
      choice("torso_velocity", est::kTorsoVelocitySourceNames,
             "kFF input: the torso's VELOCITY_MOVE commands read off the bus, or its differentiated encoders",
             [](Settings& s, const Value& v) { s.controller.estimation.torso_velocity = as<est::TorsoVelocitySource>(v); }),
      choice("imu_fallback", est::kImuFallbackNames, "a stale IMU makes iFB/fused fall back to this",
             [](Settings& s, const Value& v) { s.controller.estimation.imu_fallback = as<est::ImuFallback>(v); }),
      number("encoder_filter_time_constant_s", "s", 0.0, 0.2, "low-pass of the differentiated torso encoders",
             [](Settings& s, const Value& v) { s.controller.estimation.torso_differentiator.time_constant_s = v.number; }),
      boolean("kff_own_motion_model", true,
              "kFF through the internal model (the torso when neck and eyes act, our neck's modelled motion for the eyes); "
              "false = the paper's kFF; needs torso_velocity = commanded",
              [](Settings& s, const Value& v) { s.controller.estimation.kff_own_motion_model = v.boolean; }),
      boolean("ifb_own_motion_model", true,
              "iFB takes our own neck motion out of the gyro with the internal model; false = the paper's raw gyro (neck by the integral law)",
              [](Settings& s, const Value& v) { s.controller.estimation.ifb_own_motion_model = v.boolean; }),
      with_note(number("model_sensing_latency_ms", "ms", 0.0, 100.0,
                       "command -> boards (1) -> gyro sample in the loop (0.3 MTx + 3.7 serial): the fixed part; the 0-10 ms "
                       "sample hold is left out since over-estimating destabilizes the neck (docs/results.md)",
                       [](Settings& s, const Value& v) { s.controller.estimation.model.sensing_latency_s = v.number / 1000.0; }),
                "The internal model (fused, and the own-motion modes of kFF and iFB): the gyro's residual after removing\n"
                "the rotation our own commands predict (torso commands through a first-order response, our neck\n"
                "commands through the neck plant, both delayed by the sensing latency), extrapolated over the\n"
                "actuators' latency (neck L + Td + 2 zeta Tw, eyes likewise). The plant numbers of the robot: the\n"
                "identified neck and the assumed eyes (robot/head_dynamics.hpp, the simulated head's too)."),
      number("model_torso_time_constant_s", "s", 0.001, 0.5, "torso velocity response, first order",
             [](Settings& s, const Value& v) { s.controller.estimation.model.torso_time_constant_s = v.number; }),
      number("model_neck_gain", "", 0.5, 1.5, "neck plant K e^{-Td s}/(Tw^2 s^2 + 2 zeta Tw s + 1): K; the neck commands are divided by it when above 1 (adapted online)",
             [](Settings& s, const Value& v) { s.controller.estimation.model.neck_gain = v.number; }),
      number("model_neck_natural_period_ms", "ms", 1.0, 100.0, "... Tw",
             [](Settings& s, const Value& v) { s.controller.estimation.model.neck_natural_period_s = v.number / 1000.0; }),
      number("model_neck_damping", "", 0.05, 2.0, "... zeta",
             [](Settings& s, const Value& v) { s.controller.estimation.model.neck_damping = v.number; }),
      number("model_neck_dead_time_ms", "ms", 0.0, 200.0, "... Td; with the sensing latency at most the model's history (253 cycles)",
             [](Settings& s, const Value& v) { s.controller.estimation.model.neck_dead_time_s = v.number / 1000.0; }),
      number("model_residual_cutoff_hz", "Hz", 0.0, 50.0, "first-order low-pass on the residual (the neck's 1/(2 pi Tw)); 0 = off",
             [](Settings& s, const Value& v) { s.controller.estimation.model.residual_cutoff_hz = v.number; }),
      with_default(number("model_eye_gain", "", 0.5, 1.5, "eye plant, assumed (none identified): K; the eye commands are divided by it when above 1",
             [](Settings& s, const Value& v) { s.controller.estimation.model.eye_gain = v.number; }), kEyeResponse.gain),
      number("model_eye_natural_period_ms", "ms", 1.0, 100.0, "... Tw",
             [](Settings& s, const Value& v) { s.controller.estimation.model.eye_natural_period_s = v.number / 1000.0; }),
      number("model_eye_damping", "", 0.05, 2.0, "... zeta",
             [](Settings& s, const Value& v) { s.controller.estimation.model.eye_damping = v.number; }),
      number("model_eye_dead_time_ms", "ms", 0.0, 200.0, "... Td",
             [](Settings& s, const Value& v) { s.controller.estimation.model.eye_dead_time_s = v.number / 1000.0; }),
      boolean("model_latency_compensation", true, "extrapolate the residual over the latencies above",
              [](Settings& s, const Value& v) { s.controller.estimation.model.latency_compensation = v.boolean; }),
      number("model_rate_time_constant_s", "s", 0.005, 0.2, "low-pass of the residual's rate used by the extrapolation",
             [](Settings& s, const Value& v) { s.controller.estimation.model.rate_time_constant_s = v.number; }),
      boolean("model_residual_curvature", false,
              "the extrapolation adds h^2/2 r'' while that has predicted the residual better than the line over the last second",
              [](Settings& s, const Value& v) { s.controller.estimation.model.residual_curvature = v.boolean; }),
      or_words(number("model_ifb_residual_cutoff_hz", "Hz", 0.0, 50.0, "model_residual_cutoff_hz while the source is ifb",
                      [](Settings& s, const Value& v) { s.controller.estimation.ifb_filters.cutoff_hz = shared_or(v); }),
               kSharedWord),
      or_words(number("model_ifb_rate_time_constant_s", "s", 0.005, 0.2, "model_rate_time_constant_s while the source is ifb",
                      [](Settings& s, const Value& v) { s.controller.estimation.ifb_filters.rate_time_constant_s = shared_or(v); }),
               kSharedWord),
      or_words(number("model_fused_residual_cutoff_hz", "Hz", 0.0, 50.0, "model_residual_cutoff_hz while the source is fused",
                      [](Settings& s, const Value& v) { s.controller.estimation.fused_filters.cutoff_hz = shared_or(v); }),
               kSharedWord),
      or_words(number("model_fused_rate_time_constant_s", "s", 0.005, 0.2, "model_rate_time_constant_s while the source is fused",
                      [](Settings& s, const Value& v) { s.controller.estimation.fused_filters.rate_time_constant_s = shared_or(v); }),
               kSharedWord),
      choice("model_disturbance_pivot", est::kDisturbancePivotNames,
             "the unexplained rotation happens at: the torso (an agent pushing the body) or the IMU (eq 14)",
             [](Settings& s, const Value& v) { s.controller.estimation.model.disturbance_pivot = as<est::DisturbancePivot>(v); }),
      with_note(boolean("guard", true,
                        "stability guard (iFB with its own-motion model, fused): a limit cycle of the neck turns the "
                        "latency compensation off, retried later with a shorter horizon",
                        [](Settings& s, const Value& v) { s.controller.estimation.guard.enabled = v.boolean; }),
                "The stability guard (src/estimation/stability_guard.hpp): a reversal is a neck joint's command turning\n"
                "back by at least the swing from its extreme since the previous one; that many reversals of one joint\n"
                "within the window are a limit cycle: the model's latency horizon goes to 0 (robust mode), retried\n"
                "after the retry time at x0.25, then x0.0625, ..., watched with half the swing; a trip after the last retry\n"
                "keeps the robust mode."),
      number("guard_swing_deg_s", "deg/s", 5.0, 200.0, "a reversal of the neck command swings at least this",
             [](Settings& s, const Value& v) { s.controller.estimation.guard.swing_rad_s = v.number * kDeg; }),
      integer("guard_reversals", "", 2, est::StabilityGuard::kMaxReversals,
              "this many reversals of one neck joint within the window are a limit cycle",
              [](Settings& s, const Value& v) { s.controller.estimation.guard.reversals = static_cast<int>(v.integer); }),
      number("guard_window_s", "s", 0.1, 2.0, "... the window",
             [](Settings& s, const Value& v) { s.controller.estimation.guard.window_s = v.number; }),
      number("guard_retry_s", "s", 0.5, 3600.0, "robust mode this long after a trip before a retry with a shorter horizon",
             [](Settings& s, const Value& v) { s.controller.estimation.guard.retry_after_s = v.number; }),
      integer("guard_retries", "", 0, 8, "retries before the robust mode stays",
              [](Settings& s, const Value& v) { s.controller.estimation.guard.max_retries = static_cast<int>(v.integer); }),
      with_note(boolean("model_adaptation", true,
                        "adapt the model's neck K, Tw, zeta, Td online from our neck commands and the neck encoders (blind to pushes)",
                        [](Settings& s, const Value& v) { s.controller.estimation.adaptation.enabled = v.boolean; }),
                "Model adaptation (src/estimation/neck_adaptation.hpp): recursive prediction-error least squares of the\n"
                "neck plant on the encoder increments our own neck commands predict; updates only on informative\n"
                "samples, the model re-parametrized at most every 0.1 s, every parameter bounded around the model above."),
      number("model_adaptation_memory_s", "s", 1.0, 100.0, "forgetting time constant of the adaptation (over informative samples)",
             [](Settings& s, const Value& v) { s.controller.estimation.adaptation.memory_s = v.number; }),
      number("model_adaptation_bound", "", 0.05, 0.9, "each adapted parameter within (1 +- this) x the model's (Td: +- this x max(Td, 10 ms))",
             [](Settings& s, const Value& v) { s.controller.estimation.adaptation.bound = v.number; }),
      with_note(boolean("model_latency_adaptation", true,
                        "track the sensing latency online: the gyro cross-correlated with the encoders' head rotation",
                        [](Settings& s, const Value& v) { s.controller.estimation.latency.enabled = v.boolean; }),
                "Latency adaptation (src/estimation/sensing_latency.hpp): the lag of the bias-free gyro (root frame)\n"
                "behind the rotation the torso and neck encoders give, from the peak of their cross-correlation over\n"
                "a forgetting window (only while the head turns); replaces model_sensing_latency_ms at run time,\n"
                "rate-limited, within 0..40 ms."),
      number("gyro_deadband_deg_s", "deg/s", 0.0, 5.0, "the original's dead-band (1.1 deg/s); 0 = off",
             [](Settings& s, const Value& v) { s.controller.estimation.gyro_deadband_rad_s = v.number * kDeg; }),
      integer("bias_samples", "", 0, 5000, "gyro samples averaged at rest at start (the original's 300); 0 = no calibration",
              [](Settings& s, const Value& v) { s.controller.estimation.bias.calibration_samples = static_cast<int>(v.integer); }),
      number("bias_motion_threshold_deg_s", "deg/s", 0.5, 10.0, "calibration restarts when the head moves more than this",
             [](Settings& s, const Value& v) { s.controller.estimation.bias.calibration_motion_threshold_rad_s = v.number * kDeg; }),
      number("bias_tracking_time_constant_s", "s", 0.0, 600.0, "online bias tracking while still; 0 = off",
             [](Settings& s, const Value& v) { s.controller.estimation.bias.tracking_time_constant_s = v.number; }),
  }});

  out.push_back(Section{"stabilization", "", {
      choice("control", stab::kLawSettingNames,
             "neck_eyes: decoupled, eq 16; full: 6x6 DLS, eq 15; eyes: the eyes only",
             [](Settings& s, const Value& v) { s.controller.stabilization.law = as<stab::Law>(v); }),
      boolean("integral_neck", false, "the later iCub integral neck law for the raw-gyro iFB (ifb_own_motion_model = false)",
              [](Settings& s, const Value& v) { s.controller.stabilization.integral_neck = v.boolean; }),
      number("integral_gain", "1/s", 0.5, 19.0, "its gain (the original rejected >= 20)",
             [](Settings& s, const Value& v) { s.controller.stabilization.integral_gain = v.number; }),
      number("position_gain", "1/s", 0.0, 5.0, "hold the fixation point captured at start; 0 = off",
             [](Settings& s, const Value& v) { s.controller.stabilization.position_gain = v.number; }),
      number("neck_max_velocity_deg_s", "deg/s", 5.0, 200.0, "per neck joint",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.neck_max_velocity.setConstant(v.number * kDeg); }),
      number("eye_max_velocity_deg_s", "deg/s", 5.0, 200.0, "per eye joint",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.eye_max_velocity.setConstant(v.number * kDeg); }),
      number("neck_max_acceleration_deg_s2", "deg/s^2", 50.0, 20000.0, "per neck joint",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.neck_max_acceleration.setConstant(v.number * kDeg); }),
      number("eye_max_acceleration_deg_s2", "deg/s^2", 50.0, 20000.0, "per eye joint",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.eye_max_acceleration.setConstant(v.number * kDeg); }),
      or_words(number("depth_m", "m", 0.1, 20.0,
                      "the eyes keep still the image of what lies this far along the gaze (e.g. the scene's depth); "
                      "fixation_point = the paper's objective; `gazestab ctl SOCKET depth` changes it at run time",
                      [](Settings& s, const Value& v) { s.controller.stabilization.depth_m = v.text.empty() ? v.number : 0.0; }),
               kFixationPointWord),
      number("limit_margin_deg", "deg", 0.0, 5.0,
             "each joint is stopped this far inside its position limits, slowed toward them so that it can stop "
             "there, reacting after limit_latency_ms and decelerating at its max acceleration",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.stop.margin = v.number * kDeg; }),
      number("limit_latency_ms", "ms", 0.0, 200.0,
             "the slowdown's reaction time: e times the joint's latency L (the reading's age, the held cycle, the "
             "velocity loop's dead time and lag; the neck's L ~42 ms, up to ~55 with a plant 30 % off), the least "
             "for which the joint creeps up to the margin without overshoot (stabilization/limits.hpp)",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.stop.latency_s = v.number * 1e-3; }),
      number("vergence_min_deg", "deg", 0.5, 10.0, "vergence is never driven below this",
             [](Settings& s, const Value& v) { s.controller.stabilization.limits.vergence_min = v.number * kDeg; }),
      number("dls_sigma_threshold", "", 1e-4, 0.2,
             "damped least squares below this singular value (full law: sigma_min(J_NE) ~0.03 near home)",
             [](Settings& s, const Value& v) { s.controller.stabilization.dls.sigma_threshold = v.number; }),
      number("dls_lambda_max", "", 1e-4, 0.2, "the damping at a zero singular value",
             [](Settings& s, const Value& v) { s.controller.stabilization.dls.lambda_max = v.number; }),
  }});

  out.push_back(Section{"log", "", {
      text("file", "per-cycle timing log (docs/timing-log.md); \"\" = none",
           [](Settings& s, const Value& v) { s.log.file = v.text; }),
      number("summary_period_s", "s", 0.0, 60.0, "one summary line this often; 0 = none (below 0.1 s only 0)",
             [](Settings& s, const Value& v) { s.log.summary_period_s = v.number; }),
      with_default(number("max_file_mb", "MB", 0.0, 100000.0,
                          "the timing log is rotated (FILE -> FILE.1 -> ...) when it passes this size; 0 = only at start",
                          [](Settings& s, const Value& v) { s.log.max_file_mb = v.number; }),
                   100.0),
      with_default(integer("keep_files", "", 1, 1000,
                           "rotated timing logs kept (FILE.1 the newest); the oldest beyond is removed",
                           [](Settings& s, const Value& v) { s.log.keep_files = static_cast<int>(v.integer); }),
                   std::int64_t{5}),
      with_default(number("buffer_s", "s", 0.1, 600.0,
                          "cycles the log thread may fall behind by (a slow disk or terminal) before records are dropped and counted; about 350 bytes of memory per cycle of it",
                          [](Settings& s, const Value& v) { s.log.buffer_s = v.number; }),
                   4.0),
  }});

  out.push_back(Section{"control", "The runtime control socket (docs/control.md); `gazestab run --control-socket PATH` overrides it.", {
      optional_text(text("socket", "Unix-domain socket of `gazestab ctl` (status, enable, disable, source, hold, log), mode 0660; \"\" = none",
                         [](Settings& s, const Value& v) { s.control.socket = v.text; })),
  }});

  out.push_back(Section{"sim", "Only with transport = \"sim\": the simulated head (src/sim).", {
      integer("seed", "", 0, INT64_MAX, "plant imperfections (calibration error, gyro bias and noise)",
              [](Settings& s, const Value& v) { s.sim.seed = static_cast<std::uint64_t>(v.integer); }),
      boolean("ideal", false, "true turns every imperfection off",
              [](Settings& s, const Value& v) { s.sim.ideal = v.boolean; }),
      choice("torso_motion", kTorsoMotionNames, "exp_a: Exp A's torso waypoints at 20 deg/s, looped",
             [](Settings& s, const Value& v) { s.sim.torso_motion = std::string(kTorsoMotionNames[v.choice]); }),
  }, true});
  out.push_back(Section{"sim.plant",
                        "The simulated plant, when it differs from the head the controller's model describes ([estimation]\n"
                        "model_*): the defaults are the documented head (robot/head_dynamics.hpp).",
                        sim_plant_rows(), true});
  return out;
}

// ---- Rendering --------------------------------------------------------------------------------

std::string format_number(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string format_integer(std::int64_t v, Format f) {
  switch (f) {
    case Format::hex4: return fmt::format("0x{:04X}", v);
    case Format::hex8: return fmt::format("0x{:08X}", v);
    case Format::decimal: break;
  }
  return fmt::format("{}", v);
}

std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string format_value(const Row& row, const Value& v) {
  switch (row.type) {
    case Type::number: return v.text.empty() ? format_number(v.number) : toml_string(v.text);
    case Type::integer: return format_integer(v.integer, row.format);
    case Type::boolean: return v.boolean ? "true" : "false";
    case Type::string: return toml_string(v.text);
    case Type::choice: return toml_string(row.choices[v.choice]);
  }
  return {};
}

/// The value as the file writes it (its own type: an integer in a number row stays an integer).
std::string format_node(const Row& row, const toml::node& node) {
  if (auto d = node.value_exact<double>()) return format_number(*d);
  if (auto i = node.value_exact<std::int64_t>()) return format_integer(*i, row.format);
  if (auto b = node.value_exact<bool>()) return *b ? "true" : "false";
  if (auto t = node.value_exact<std::string>()) return toml_string(*t);
  std::ostringstream out;
  out << "<" << node.type() << ">";
  return out.str();
}

void comment_lines(std::string& out, std::string_view text) {
  while (!text.empty()) {
    const auto end = text.find('\n');
    out += fmt::format("# {}\n", text.substr(0, end));
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
}

}  // namespace

const toml::table* find_section(const toml::table& root, std::string_view name) {
  const toml::table* t = &root;
  while (!name.empty() && t != nullptr) {
    const auto dot = name.find('.');
    t = t->get_as<toml::table>(name.substr(0, dot));
    name = dot == std::string_view::npos ? std::string_view{} : name.substr(dot + 1);
  }
  return t;
}

const std::vector<Section>& sections() {
  static const std::vector<Section> kSections = make_sections();
  return kSections;
}

std::string row_summary(const Row& row) {
  std::string s;
  switch (row.type) {
    case Type::number:
      for (const std::string_view word : row.choices) s += fmt::format("\"{}\" or ", word);
      s += fmt::format("{}{}..{}", row.unit.empty() ? "" : fmt::format("{}, ", row.unit), row.min, row.max);
      break;
    case Type::integer:
      s = fmt::format("{}{}..{}", row.unit.empty() ? "" : fmt::format("{}, ", row.unit),
                      format_integer(row.imin, row.format), format_integer(row.imax, row.format));
      break;
    case Type::choice:
      for (std::size_t i = 0; i < row.choices.size(); ++i) {
        s += (i == 0 ? "" : " | ") + std::string(row.choices[i]);
      }
      break;
    case Type::boolean:
    case Type::string:
      break;
  }
  if (!row.required) {
    s += fmt::format("{}optional, default {}", s.empty() ? "" : "; ", format_value(row, row.fallback));
  }
  return s;
}

std::string render_settings_file(const std::filesystem::path& file) {
  const toml::table table = config::parse_file_with_includes(file);
  std::string out;
  {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line) && line.starts_with("#")) out += line + "\n";
  }
  for (const Section& section : sections()) {
    const toml::table* sub = find_section(table, section.name);
    if (sub == nullptr && section.sim_only) continue;
    std::vector<std::pair<std::string, std::string>> lines;  // "key = value", comment
    for (const Row& row : section.rows) {
      const toml::node* node = sub != nullptr ? sub->get(row.key) : nullptr;
      std::string assignment;
      if (node != nullptr) {
        assignment = fmt::format("{} = {}", row.key, format_node(row, *node));
      } else if (!row.required) {
        assignment = fmt::format("{} = {}", row.key, format_value(row, row.fallback));
      } else {
        assignment = fmt::format("# {} = (missing: required)", row.key);
      }
      const std::string summary = row_summary(row);
      lines.emplace_back(std::move(assignment),
                         summary.empty() ? std::string(row.description)
                                         : fmt::format("{} [{}]", row.description, summary));
    }
    std::size_t width = 0;
    for (const auto& l : lines) width = std::max(width, l.first.size());
    out += "\n";
    if (!section.description.empty()) comment_lines(out, section.description);
    if (!section.name.empty()) out += fmt::format("[{}]\n", section.name);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (!section.rows[i].note.empty()) comment_lines(out, section.rows[i].note);
      out += fmt::format("{:<{}}  # {}\n", lines[i].first, width, lines[i].second);
    }
  }
  return out;
}

std::string render_reference() {
  std::string out =
      "# gazestab settings reference\n\n"
      "Generated by `gazestab config-reference` from the settings schema "
      "(src/app/settings_schema.cpp). Every key is required unless a default is given; unknown "
      "keys are refused. A file may start with `include = \"BASE.toml\"` (relative to it): its "
      "keys then replace the base's.\n";
  for (const Section& section : sections()) {
    out += fmt::format("\n## {}\n\n", section.name.empty() ? "(top level)" : fmt::format("[{}]", section.name));
    if (!section.description.empty()) out += fmt::format("{}\n\n", section.description);
    out += "| key | type | unit | range / choices | default | description |\n";
    out += "|---|---|---|---|---|---|\n";
    for (const Row& row : section.rows) {
      static constexpr std::array<std::string_view, 5> kTypes{"number", "integer", "boolean", "string", "choice"};
      std::string range;
      if (row.type == Type::number) {
        for (const std::string_view word : row.choices) range += fmt::format("\"{}\" or ", word);
        range += fmt::format("{}..{}", row.min, row.max);
      }
      if (row.type == Type::integer) {
        range = fmt::format("{}..{}", format_integer(row.imin, row.format), format_integer(row.imax, row.format));
      }
      if (row.type == Type::choice) {
        for (std::size_t i = 0; i < row.choices.size(); ++i) range += (i == 0 ? "" : " \\| ") + std::string(row.choices[i]);
      }
      out += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", row.key,
                         kTypes[static_cast<std::size_t>(row.type)], row.unit, range,
                         row.required ? "required" : format_value(row, row.fallback), row.description);
    }
  }
  return out;
}

}  // namespace gazestab::app::schema
