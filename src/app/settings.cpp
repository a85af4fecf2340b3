#include "app/settings.hpp"

#include <fmt/format.h>

#include <numbers>

#include "config/toml_reader.hpp"
#include "loop/bus_load.hpp"
#include "config/robot_loader.hpp"

namespace gazestab::app {
namespace {

using config::TableReader;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kMs = 1'000'000;

void read_loop(TableReader t, Settings& s) {
  auto& c = s.controller;
  c.rate_hz = t.number("rate_hz", 10.0, 2000.0);
  c.command_divider = static_cast<int>(t.integer("command_divider", 1, 100));
  s.rt.priority = static_cast<int>(t.integer("priority", 0, 99));
  s.rt.cpu = static_cast<int>(t.integer("cpu", -1, 1023));
  s.rt.lock_memory = t.boolean_or("lock_memory", true);
  t.done();
}

void read_can(TableReader t, Settings& s) {
  auto& c = s.controller;
  s.can_iface = t.string("iface");
  if (s.can_iface.empty() || s.can_iface.size() > 15) t.fail("iface", "must be 1..15 characters");
  c.board_velocity_timeout_ms = static_cast<int>(t.integer("board_velocity_timeout_ms", 10, 2000));
  c.command_accel_deg_s2 = t.number("command_accel_deg_s2", 0.0, 1e6);
  c.encoder_timeout_ns = t.integer("encoder_timeout_ms", 5, 1000) * kMs;
  c.torso_command_timeout_ns = t.integer("torso_command_timeout_ms", 10, 2000) * kMs;
  s.max_bus_load = t.number("max_bus_load", 0.05, 0.5);
  t.done();
  if (1000.0 / c.rate_hz * c.command_divider >= c.board_velocity_timeout_ms) {
    t.fail("board_velocity_timeout_ms",
           "commands would come slower than the boards' velocity watchdog");
  }
}

void read_imu(TableReader t, Settings& s) {
  auto& c = s.controller;
  s.imu_port.port = t.string("port");
  s.imu_port.baud = static_cast<int>(t.integer("baud", 9600, 921600));
  s.imu_port.stop_bits = static_cast<int>(t.integer("stop_bits", 1, 2));
  c.configure_imu = t.boolean_or("configure", true);
  c.imu.output_mode = static_cast<std::uint16_t>(t.integer("output_mode", 0, 0xFFFF));
  c.imu.output_settings = static_cast<std::uint32_t>(t.integer("output_settings", 0, 0xFFFFFFFF));
  c.imu.period = static_cast<std::uint16_t>(t.integer("period", 225, 1152));
  c.imu.retries = static_cast<unsigned>(t.integer("retries", 0, 20));
  c.imu.timeout_ns = t.integer("config_timeout_ms", 10, 5000) * kMs;
  c.imu_timeout_ns = t.integer("timeout_ms", 5, 1000) * kMs;
  t.done();
  if (const auto why = xsens::validate(c.imu); !why.empty()) t.fail("output_mode", std::string(why));
  const auto layout = xsens::mtdata_layout(c.imu.output_mode, c.imu.output_settings);
  if (!layout.supported || !layout.gyr) {
    t.fail("output_settings", "the MTData layout must carry the calibrated gyro");
  }
}

est::Source source_from(const std::string& name) {
  if (name == "kff") return est::Source::kff;
  if (name == "ifb") return est::Source::ifb;
  if (name == "fused") return est::Source::fused;
  return est::Source::none;
}

void read_estimation(TableReader t, Settings& s) {
  auto& e = s.controller.estimation;
  e.source = source_from(t.choice("source", {"none", "kff", "ifb", "fused"}));
  e.torso_velocity = t.choice("torso_velocity", {"commanded", "encoders"}) == "encoders"
                         ? est::TorsoVelocitySource::encoders
                         : est::TorsoVelocitySource::commanded;
  e.imu_fallback = t.choice("imu_fallback", {"kff", "zero"}) == "zero" ? est::ImuFallback::zero
                                                                        : est::ImuFallback::kff;
  e.torso_differentiator.time_constant_s = t.number("encoder_filter_time_constant_s", 0.0, 0.2);
  e.kff_own_motion_model = t.boolean_or("kff_own_motion_model", true);
  e.ifb_own_motion_model = t.boolean_or("ifb_own_motion_model", true);
  // The internal model (est::InternalModelParams): sensing latency, torso response, identified
  // neck, assumed eyes, latency compensation.
  e.model.sensing_latency_s = t.number("model_sensing_latency_ms", 0.0, 100.0) / 1000.0;
  e.model.torso_time_constant_s = t.number("model_torso_time_constant_s", 0.001, 0.5);
  e.model.neck_gain = t.number("model_neck_gain", 0.5, 1.5);
  e.model.neck_natural_period_s = t.number("model_neck_natural_period_ms", 1.0, 100.0) / 1000.0;
  e.model.neck_damping = t.number("model_neck_damping", 0.05, 2.0);
  e.model.neck_dead_time_s = t.number("model_neck_dead_time_ms", 0.0, 200.0) / 1000.0;
  e.model.residual_cutoff_hz = t.number("model_residual_cutoff_hz", 0.0, 50.0);
  e.model.eye_natural_period_s = t.number("model_eye_natural_period_ms", 1.0, 100.0) / 1000.0;
  e.model.eye_damping = t.number("model_eye_damping", 0.05, 2.0);
  e.model.eye_dead_time_s = t.number("model_eye_dead_time_ms", 0.0, 200.0) / 1000.0;
  e.model.latency_compensation = t.boolean_or("model_latency_compensation", true);
  e.model.rate_time_constant_s = t.number("model_rate_time_constant_s", 0.005, 0.2);
  e.model.disturbance_pivot = t.choice("model_disturbance_pivot", {"torso", "imu"}) == "imu"
                                  ? est::DisturbancePivot::imu
                                  : est::DisturbancePivot::torso;
  const double neck_delay_cycles =
      (e.model.sensing_latency_s + e.model.neck_dead_time_s) * s.controller.rate_hz;
  if (neck_delay_cycles > est::JointResponseModel::kMaxInputs - 3) {
    t.fail("model_neck_dead_time_ms",
           fmt::format("sensing latency + neck dead time = {:.0f} loop cycles, more than the "
                       "model's history of {} cycles",
                       neck_delay_cycles, est::JointResponseModel::kMaxInputs - 3));
  }
  e.gyro_deadband_rad_s = t.number("gyro_deadband_deg_s", 0.0, 5.0) * kDeg;
  e.bias.calibration_samples = static_cast<int>(t.integer("bias_samples", 0, 5000));
  e.bias.calibration_motion_threshold_rad_s = t.number("bias_motion_threshold_deg_s", 0.5, 10.0) * kDeg;
  e.bias.tracking_time_constant_s = t.number("bias_tracking_time_constant_s", 0.0, 600.0);
  t.done();
}

void read_stabilization(TableReader t, Settings& s) {
  auto& p = s.controller.stabilization;
  const auto control = t.choice("control", {"eyes", "neck_eyes", "full"});
  p.law = control == "eyes" ? stab::Law::eyes_only
          : control == "full" ? stab::Law::full : stab::Law::decoupled;
  p.integral_neck = t.boolean_or("integral_neck", false);
  p.integral_gain = t.number("integral_gain", 0.5, 19.0);
  p.position_gain = t.number("position_gain", 0.0, 5.0);
  p.limits.neck_max_velocity.setConstant(t.number("neck_max_velocity_deg_s", 5.0, 200.0) * kDeg);
  p.limits.eye_max_velocity.setConstant(t.number("eye_max_velocity_deg_s", 5.0, 200.0) * kDeg);
  p.limits.neck_max_acceleration.setConstant(
      t.number("neck_max_acceleration_deg_s2", 50.0, 20000.0) * kDeg);
  p.limits.eye_max_acceleration.setConstant(
      t.number("eye_max_acceleration_deg_s2", 50.0, 20000.0) * kDeg);
  p.limits.position_margin = t.number("position_margin_deg", 0.0, 15.0) * kDeg;
  p.limits.vergence_min = t.number("vergence_min_deg", 0.5, 10.0) * kDeg;
  p.dls.sigma_threshold = t.number("dls_sigma_threshold", 1e-4, 0.2);
  p.dls.lambda_max = t.number("dls_lambda_max", 1e-4, 0.2);
  t.done();
}

void read_log(TableReader t, Settings& s) {
  s.log.file = t.string("file");
  s.log.summary_period_s = t.number("summary_period_s", 0.1, 60.0);
  t.done();
}

void read_sim(TableReader t, Settings& s) {
  s.sim.seed = static_cast<std::uint64_t>(t.integer("seed", 0, INT64_MAX));
  s.sim.ideal = t.boolean_or("ideal", false);
  s.sim.torso_motion = t.choice("torso_motion", {"none", "exp_a"});
  t.done();
}

void check_bus_load(TableReader& root, const Settings& s) {
  const auto& c = s.controller;
  const auto load = loop::bus_load(s.robot, c.rate_hz / c.command_divider, kNumHeadJoints);
  if (load.fraction > s.max_bus_load) {
    root.fail("loop.rate_hz",
              fmt::format("CAN bus load {:.0f} % (commands {:.0f} kbit/s + broadcasts {:.0f} "
                          "kbit/s at {} bit/s) exceeds can.max_bus_load {:.0f} %",
                          100 * load.fraction, load.command_bits_per_s / 1e3,
                          load.broadcast_bits_per_s / 1e3, s.robot.can_bitrate,
                          100 * s.max_bus_load));
  }
}

}  // namespace

Settings load_settings(const std::filesystem::path& file) {
  const toml::table table = config::parse_file(file);
  TableReader root(table, file.string(), "");
  Settings s;
  s.file = file;
  s.robot_file = file.parent_path() / root.string("robot");
  try {
    s.robot = load_robot_description(s.robot_file);
  } catch (const ConfigError& e) {
    root.fail("robot", e.what());
  }
  s.transport = root.choice("transport", {"hardware", "sim"}) == "sim" ? TransportKind::sim
                                                                      : TransportKind::hardware;
  read_loop(root.table("loop"), s);
  read_can(root.table("can"), s);
  read_imu(root.table("imu"), s);
  read_estimation(root.table("estimation"), s);
  read_stabilization(root.table("stabilization"), s);
  read_log(root.table("log"), s);
  if (s.transport == TransportKind::sim) {
    read_sim(root.table("sim"), s);
  } else if (root.has("sim")) {
    root.fail("sim", "only allowed with transport = \"sim\"");
  }
  root.done();
  check_bus_load(root, s);
  return s;
}

sim::SimParams to_sim_params(const Settings& s, std::int64_t start_ns) {
  sim::SimParams p;
  p.ideal = s.sim.ideal;
  p.start_time_ns = start_ns;
  p.mt_start_in_measurement = !s.controller.configure_imu;
  p.mt_period = s.controller.imu.period;
  p.mt_output_mode = s.controller.imu.output_mode;
  p.mt_output_settings = s.controller.imu.output_settings;
  p.serial_baud = static_cast<std::uint32_t>(s.imu_port.baud);
  p.serial_bits_per_byte = s.imu_port.stop_bits == 2 ? 11u : 10u;
  return p;
}

}  // namespace gazestab::app
