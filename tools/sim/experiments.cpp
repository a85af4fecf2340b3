#include "experiments.hpp"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string_view>
#include <thread>

#include <fmt/format.h>

#include "sim/lockstep.hpp"
#include "camera/camera.hpp"
#include "camera/optical_flow.hpp"
#include "camera/scene.hpp"
#include "sim/torso_motion.hpp"
#include "wall_flow.hpp"

namespace gazestab::experiments {

const char* to_string(Experiment e) noexcept {
  switch (e) {
    case Experiment::A: return "A";
    case Experiment::B: return "B";
    case Experiment::C: return "C";
  }
  return "unknown";
}

bool parse_experiment(const std::string& text, Experiment& out) noexcept {
  if (text.size() != 1) return false;
  switch (std::toupper(static_cast<unsigned char>(text[0]))) {
    case 'A': out = Experiment::A; return true;
    case 'B': out = Experiment::B; return true;
    case 'C': out = Experiment::C; return true;
    default: return false;
  }
}

const char* control_name(stab::Law law) noexcept {
  return stab::kLawSettingNames[static_cast<std::size_t>(law)].data();
}

std::string condition_name(const Condition& c) {
  if (c.baseline()) return "baseline";
  return std::string(est::to_string(c.source)) + "_" + control_name(c.law) + (c.at_scene_depth ? "_wall" : "");
}

double scene_depth_m(const RobotDescription& robot, const sim::SimParams& plant) {
  kin::JointVector q;
  for (int j = 0; j < kNumJoints; ++j) q(j) = plant.initial_q_deg[static_cast<std::size_t>(j)] * std::numbers::pi / 180.0;
  kin::HeadKinematicsData data;
  kin::compute(robot, q, data);
  const Eigen::Vector3d o_c = 0.5 * (data.o_left + data.o_right);
  const Eigen::Vector3d u = (data.x_fp - o_c).normalized();
  return (camera::DefaultSceneConfig{}.wall_x_root - o_c.x()) / u.x();
}

double experiment_a_duration_s() {
  // The torso host's own open-loop integration (SimTransport::torso_host_cycle), at its rate.
  motion::WaypointTorso torso(motion::kExperimentAWaypoints, sim::SimTransport::kTorsoSpeedDegS,
                              sim::SimTransport::kTorsoPauseS, false);
  const double dt = static_cast<double>(sim::SimTransport::kTorsoPeriodNs) * 1e-9;
  motion::TorsoDeg q{};
  double t = 0.0;
  while (!torso.finished() && t < 600.0) {
    const auto v = torso.command(t, q);
    for (std::size_t i = 0; i < q.size(); ++i) q[i] += v[i] * dt;
    t += dt;
  }
  return t;
}

namespace {

constexpr double kCalibrationS = 4.0;     // TorsoScript::start_delay_s: gyro bias at rest first
constexpr double kSettleS = 0.5;          // frames kept after the torso stops
constexpr double kPushDurationS = 20.0;   // Exp B
constexpr double kPushAmplitudeBDeg = 10.0;
constexpr double kPushAmplitudeCDeg = 5.0;  // on top of A's +-20 deg: stays near the torso's limits

std::uint64_t push_seed(std::uint64_t seed) { return seed * 7919u + 17u; }

}  // namespace

ExperimentSpec make_experiment(Experiment id, std::uint64_t seed) {
  using est::Source;
  using stab::Law;
  ExperimentSpec spec;
  spec.id = id;
  spec.conditions.push_back(Condition{Source::none, Law::decoupled});
  spec.script.start_delay_s = kCalibrationS;
  spec.script.loop = false;
  spec.window_start_s = kCalibrationS;
  const double a_end = kCalibrationS + experiment_a_duration_s() + kSettleS;
  switch (id) {
    case Experiment::A:
      for (const Source s : {Source::kff, Source::ifb, Source::fused}) {
        for (const Law l : {Law::eyes_only, Law::decoupled}) spec.conditions.push_back({s, l});
      }
      for (const Source s : {Source::kff, Source::ifb}) spec.conditions.push_back({s, Law::full});
      spec.script.self_motion = true;
      spec.window_end_s = a_end;
      spec.sample_time_s = kCalibrationS + 0.6;  // mid first leg: torso yaw at full speed
      break;
    case Experiment::B:
      for (const Law l : {Law::eyes_only, Law::decoupled}) spec.conditions.push_back({Source::ifb, l});
      spec.script.push_amplitude_deg = kPushAmplitudeBDeg;
      spec.script.push_seed = push_seed(seed);
      spec.window_end_s = kCalibrationS + kPushDurationS;
      spec.sample_time_s = kCalibrationS + 3.0;
      break;
    case Experiment::C:
      for (const Law l : {Law::decoupled, Law::eyes_only}) {
        for (const Source s : {Source::kff, Source::ifb, Source::fused}) spec.conditions.push_back({s, l});
      }
      spec.script.self_motion = true;
      spec.script.push_amplitude_deg = kPushAmplitudeCDeg;
      spec.script.push_seed = push_seed(seed);
      spec.window_end_s = a_end;
      spec.sample_time_s = kCalibrationS + 0.6;
      break;
  }
  const std::size_t paper_conditions = spec.conditions.size();
  for (std::size_t i = 1; i < paper_conditions; ++i) {
    if (spec.conditions[i].law == Law::full) continue;
    Condition at_wall = spec.conditions[i];
    at_wall.at_scene_depth = true;
    spec.conditions.push_back(at_wall);
  }
  return spec;
}

app::Settings condition_settings(const RunOptions& options, const Condition& condition) {
  app::Settings s = options.settings;
  s.sim.ideal = options.ideal;
  s.controller.estimation.source = condition.source;
  s.controller.stabilization.law = condition.law;
  s.controller.stabilization.depth_m = condition.at_scene_depth ? scene_depth_m(s.robot, plant_params(options)) : 0.0;
  if (condition.baseline()) {
    // No compensation: without an estimate only the position hold would still move the head.
    s.controller.stabilization.position_gain = 0.0;
    s.controller.stabilization.integral_neck = false;
  }
  return s;
}

void advance_counting_safe(sim::LockstepSim& sim, std::int64_t t_ns, std::int64_t window_start_ns,
                           std::uint64_t& safe_cycles) {
  while (sim.head().now_ns() < t_ns) {
    const auto& r = sim.step();
    if (sim.head().now_ns() > window_start_ns && r.safe != loop::SafeReason::none) ++safe_cycles;
  }
}

sim::SimParams plant_params(const RunOptions& options) {
  sim::SimParams sp = sim::draw_plant(app::to_sim_params(options.settings, 0), options.plant_spread,
                                      options.seed);
  sp.ideal = options.ideal;
  return sp;
}

std::string describe_plant(const sim::SimParams& p) {
  const auto joint = [](const sim::JointDynamics& d) {
    return fmt::format("K {:.3f} Tw {:.1f} ms zeta {:.3f} Td {:.1f} ms", d.gain, d.Tw_s * 1e3, d.zeta,
                       d.dead_time_s * 1e3);
  };
  return fmt::format("neck {}; eyes {}; torso tau {:.1f} ms; imu +{:.1f} ms, phase {}", joint(p.neck),
                     joint(p.eyes), p.torso.tau_s * 1e3, p.imu_extra_latency_s * 1e3,
                     p.imu_sample_phase_s ? fmt::format("{:.2f} ms", *p.imu_sample_phase_s * 1e3)
                                          : std::string("random"));
}

std::string plant_json(const sim::SimParams& p) {
  const auto joint = [](const sim::JointDynamics& d) {
    return fmt::format("{{\"gain\": {:.4f}, \"natural_period_ms\": {:.3f}, \"damping\": {:.4f}, "
                       "\"dead_time_ms\": {:.3f}}}",
                       d.gain, d.Tw_s * 1e3, d.zeta, d.dead_time_s * 1e3);
  };
  return fmt::format("{{\"neck\": {}, \"eyes\": {}, \"torso_time_constant_ms\": {:.3f}, "
                     "\"imu_extra_latency_ms\": {:.3f}, \"imu_sample_phase_ms\": {}}}",
                     joint(p.neck), joint(p.eyes), p.torso.tau_s * 1e3, p.imu_extra_latency_s * 1e3,
                     p.imu_sample_phase_s ? fmt::format("{:.3f}", *p.imu_sample_phase_s * 1e3)
                                          : std::string("\"random\""));
}

std::optional<std::vector<std::uint64_t>> parse_seeds(const std::string& text) {
  const auto number = [](std::string_view digits, std::uint64_t& out) {
    if (digits.empty() || digits.size() > 18) return false;
    out = 0;
    for (const char c : digits) {
      if (c < '0' || c > '9') return false;
      out = out * 10 + static_cast<std::uint64_t>(c - '0');
    }
    return true;
  };
  std::vector<std::uint64_t> seeds;
  std::string_view rest = text;
  while (true) {
    const auto comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    const auto dash = item.find('-');
    std::uint64_t first = 0;
    std::uint64_t last = 0;
    if (!number(item.substr(0, dash), first)) return std::nullopt;
    last = first;
    if (dash != std::string_view::npos && (!number(item.substr(dash + 1), last) || last < first)) {
      return std::nullopt;
    }
    if (last - first >= 100000) return std::nullopt;
    for (std::uint64_t seed = first; seed <= last; ++seed) seeds.push_back(seed);
    if (comma == std::string_view::npos) return seeds;
    rest.remove_prefix(comma + 1);
  }
}

std::string ignored_setting(const app::Settings& s, const app::Settings& reference) {
  if (s.transport != app::TransportKind::sim) return "transport must be \"sim\" (the experiments simulate the head)";
  if (s.sim.seed != reference.sim.seed) return "[sim] seed is ignored: the seed comes from the command line";
  if (s.sim.ideal != reference.sim.ideal) return "[sim] ideal is ignored: use --ideal";
  if (s.sim.torso_motion != reference.sim.torso_motion) {
    return "[sim] torso_motion is ignored: each experiment has its own torso motion";
  }
  if (s.controller.estimation.source != reference.controller.estimation.source) {
    return "[estimation] source is ignored: each condition sets its own";
  }
  if (s.controller.stabilization.law != reference.controller.stabilization.law) {
    return "[stabilization] control is ignored: each condition sets its own";
  }
  if (s.controller.stabilization.depth_m != reference.controller.stabilization.depth_m) {
    return "[stabilization] depth_m is ignored: each condition is at the fixation point or the wall";
  }
  if (s.log.file != reference.log.file) return "[log] file is ignored: the experiments write no timing log";
  return {};
}

double floor_multiple(double residual, double floor) {
  return floor > 0.0 ? residual / floor : std::numeric_limits<double>::quiet_NaN();
}

double achievable_share_pct(double baseline, double residual, double floor) {
  return baseline > floor ? 100.0 * (baseline - residual) / (baseline - floor)
                          : std::numeric_limits<double>::quiet_NaN();
}

ConditionResult run_condition(const ExperimentSpec& spec, const Condition& condition,
                              const RunOptions& options, const std::function<void()>& frame_done) {
  ConditionResult out;
  out.condition = condition;
  const app::Settings s = condition_settings(options, condition);
  const sim::SimParams sp = plant_params(options);

  camera::DefaultSceneConfig scene_config;
  scene_config.seed = options.seed;
  const camera::Camera cam(camera::make_default_scene(scene_config), camera::Intrinsics{},
                           options.supersample);

  sim::LockstepSim sim(s.robot, s.controller, sp, options.seed, spec.script);

  const auto frame_ns = static_cast<std::int64_t>(std::llround(1e9 / options.frame_rate_hz));
  const auto start_ns = static_cast<std::int64_t>(std::llround(spec.window_start_s * 1e9));
  const auto end_ns = static_cast<std::int64_t>(std::llround(spec.window_end_s * 1e9));
  const auto sample_ns = static_cast<std::int64_t>(std::llround(spec.sample_time_s * 1e9));
  const double motion_start_s = spec.script.start_delay_s;

  // The plant's state at exactly `t_ns` (the controller's period divides the frame period).
  auto advance_to = [&](std::int64_t t_ns) { advance_counting_safe(sim, t_ns, start_ns, out.safe_cycles); };
  // The same noise for every condition at a given frame: seeded by (seed, frame index).
  auto noisy_render = [&](const Eigen::Matrix4d& H_root_cam, std::int64_t frame_index, cv::Mat& img) {
    cam.render(H_root_cam, img);
    if (options.sensor_noise > 0.0) {
      cv::RNG rng(options.seed * 1'000'003u + static_cast<std::uint64_t>(frame_index) + 1u);
      camera::add_sensor_noise(img, options.sensor_noise, rng);
    }
  };

  cv::Mat prev;
  cv::Mat next;
  cv::Mat floor_frame;
  cv::Mat flow;
  std::int64_t k = 0;
  std::int64_t t_ns = start_ns - frame_ns;
  advance_to(t_ns);
  Eigen::Matrix4d prev_pose = sim.head().true_left_camera_pose();
  noisy_render(prev_pose, k, prev);
  std::int64_t best_sample_err = std::numeric_limits<std::int64_t>::max();
  double sum = 0.0;
  double sum_authors = 0.0;
  double sum_wall = 0.0;
  double sum_wall_floor = 0.0;
  double sum_floor = 0.0;
  for (t_ns = start_ns; t_ns < end_ns; t_ns += frame_ns) {
    ++k;
    advance_to(t_ns);
    const Eigen::Matrix4d pose = sim.head().true_left_camera_pose();
    noisy_render(pose, k, next);
    camera::flow_paper(prev, next, flow);
    const double p = camera::optfl_paper_from_flow(flow);
    camera::flow_authors(prev, next, flow);
    const double a = camera::optfl_authors_from_flow(flow);
    const FramePairFlow wall = frame_pair_flow(prev_pose, pose, cam.intrinsics(), scene_config.wall_x_root);
    sum_wall += wall.px;
    sum_wall_floor += wall.floor.px;
    if (options.floor_frames) {
      Eigen::Matrix4d turned = pose;
      turned.topLeftCorner<3, 3>() = wall.floor.R;
      noisy_render(turned, k, floor_frame);
      camera::flow_paper(prev, floor_frame, flow);
      out.optfl_floor.push_back(camera::optfl_paper_from_flow(flow));
      sum_floor += out.optfl_floor.back();
    }
    prev_pose = pose;
    const double t_rel = static_cast<double>(sim.head().now_ns()) * 1e-9 - motion_start_s;
    out.t_s.push_back(t_rel);
    out.optfl.push_back(p);
    out.optfl_authors.push_back(a);
    sum += p;
    sum_authors += a;
    const std::int64_t err = std::abs(t_ns - sample_ns);
    if (err < best_sample_err) {
      best_sample_err = err;
      out.sample_prev = prev.clone();
      out.sample_next = next.clone();
      out.sample_t_s = t_rel;
    }
    cv::swap(prev, next);  // render() reuses `next`'s buffer only when prev does not share it
    if (frame_done) frame_done();
  }
  const auto n = static_cast<double>(out.optfl.size());
  if (n > 0.0) {
    out.optfl_mean = sum / n;
    out.optfl_authors_mean = sum_authors / n;
    out.wall_flow_px = sum_wall / n;
    out.wall_floor_px = sum_wall_floor / n;
  }
  out.optfl_floor_mean = options.floor_frames && n > 0.0 ? sum_floor / n : std::numeric_limits<double>::quiet_NaN();
  return out;
}

ExperimentResult run_experiment(const ExperimentSpec& spec, const RunOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  ExperimentResult result;
  result.spec = spec;
  result.conditions.resize(spec.conditions.size());

  const double frame_s = 1.0 / options.frame_rate_hz;
  const auto frames_per_condition =
      static_cast<std::size_t>(std::ceil((spec.window_end_s - spec.window_start_s) / frame_s - 1e-9));
  const std::size_t total = frames_per_condition * spec.conditions.size();

  std::atomic<std::size_t> next_condition{0};
  std::atomic<std::size_t> frames_done{0};
  std::atomic<std::size_t> conditions_done{0};
  std::atomic<int> running{0};
  std::mutex error_mutex;
  std::exception_ptr error;

  const int n_threads = std::max(1, std::min<int>(options.threads, static_cast<int>(spec.conditions.size())));
  // Each worker renders and computes flow on its own thread; OpenCV's pool stays out of it so
  // two workers do not oversubscribe two cores (and results never depend on the thread count).
  // Set once, here: the setting is process-wide (TBB), and changing it while another worker is
  // inside OpenCV is a race (it crashed a test run).
  const int cv_threads_before = cv::getNumThreads();
  cv::setNumThreads(1);
  auto worker = [&]() {
    for (;;) {
      const std::size_t i = next_condition.fetch_add(1);
      if (i >= spec.conditions.size()) break;
      try {
        result.conditions[i] =
            run_condition(spec, spec.conditions[i], options, [&] { frames_done.fetch_add(1); });
        conditions_done.fetch_add(1);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
    running.fetch_sub(1);
  };
  std::vector<std::thread> threads;
  running = n_threads;
  for (int i = 0; i < n_threads; ++i) threads.emplace_back(worker);
  while (running.load() > 0) {
    if (options.progress) options.progress(conditions_done.load(), frames_done.load(), total);
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  for (auto& t : threads) t.join();
  cv::setNumThreads(cv_threads_before);
  if (options.progress) options.progress(conditions_done.load(), frames_done.load(), total);
  if (error) std::rethrow_exception(error);

  const ConditionResult& base = result.conditions.front();
  for (auto& c : result.conditions) {
    c.wall_floor_multiple = floor_multiple(c.wall_flow_px, c.wall_floor_px);
    c.wall_achievable_pct = achievable_share_pct(base.wall_flow_px, c.wall_flow_px, c.wall_floor_px);
    c.floor_multiple = floor_multiple(c.optfl_mean, c.optfl_floor_mean);
    c.achievable_share_pct = achievable_share_pct(base.optfl_mean, c.optfl_mean, c.optfl_floor_mean);
    if (c.condition.baseline()) continue;
    if (base.optfl_mean > 0.0) c.reduction_pct = 100.0 * (1.0 - c.optfl_mean / base.optfl_mean);
    if (base.optfl_authors_mean > 0.0) {
      c.reduction_authors_pct = 100.0 * (1.0 - c.optfl_authors_mean / base.optfl_authors_mean);
    }
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

const ConditionResult* find(const ExperimentResult& result, est::Source source, stab::Law law) {
  for (const auto& c : result.conditions) {
    if (c.condition.source == source && (c.condition.baseline() || c.condition.law == law)) return &c;
  }
  return nullptr;
}

Comparisons compare(const ExperimentResult& result, bool authors_metric) {
  using est::Source;
  using stab::Law;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto red = [&](Source s, Law l) {
    const ConditionResult* c = find(result, s, l);
    if (c == nullptr) return nan;
    return authors_metric ? c->reduction_authors_pct : c->reduction_pct;
  };
  auto mean_of = [](std::initializer_list<double> xs) {
    double sum = 0.0;
    int n = 0;
    for (const double x : xs) {
      if (std::isnan(x)) continue;
      sum += x;
      ++n;
    }
    return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
  };
  const double ke = red(Source::kff, Law::eyes_only);
  const double kn = red(Source::kff, Law::decoupled);
  const double ie = red(Source::ifb, Law::eyes_only);
  const double in = red(Source::ifb, Law::decoupled);
  Comparisons c{};
  c.mean_reduction_pct = mean_of({ke, kn, ie, in});
  c.kff_over_ifb_pct = mean_of({ke - ie, kn - in});
  c.neck_eyes_over_eyes_pct = mean_of({kn - ke, in - ie});
  return c;
}

}  // namespace gazestab::experiments
