#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

#include "sim/lockstep.hpp"
#include "camera/camera.hpp"
#include "camera/scene.hpp"
#include "experiments.hpp"
#include "wall_flow.hpp"

namespace gazestab::experiments {
namespace {

/// SlipResult's limit_steps and min_room_deg from the plant's joints.
void record_limits(const sim::JointPlant& joints, SlipResult& r) {
  constexpr int kFirst = index(Joint::neck_pitch);
  r.limit_steps = 0;
  for (int i = kFirst; i < kNumJoints; ++i) r.limit_steps += joints.limit_hits()[static_cast<std::size_t>(i)];
  r.min_room_deg = joints.closest_approach().tail<kNumJoints - kFirst>().minCoeff() * 180.0 / std::numbers::pi;
}

SlipResult run_condition_slip(const ExperimentSpec& spec, const Condition& condition,
                              const RunOptions& options) {
  const app::Settings s = condition_settings(options, condition);
  sim::LockstepSim sim(s.robot, s.controller, plant_params(options), options.seed, spec.script);
  SlipResult r;
  r.condition = condition;
  const auto start_ns = static_cast<std::int64_t>(std::llround(spec.window_start_s * 1e9));
  const auto run_until = [&](double t_s) {
    advance_counting_safe(sim, std::llround(t_s * 1e9), start_ns, r.safe_cycles);
  };
  const camera::Intrinsics k{};
  const double wall_x = camera::DefaultSceneConfig{}.wall_x_root;
  const double frame_s = 1.0 / options.frame_rate_hz;
  run_until(spec.window_start_s - frame_s);
  Eigen::Matrix4d prev = sim.head().true_left_camera_pose();
  double flow = 0.0;
  double floor = 0.0;
  double turned = 0.0;
  int frames = 0;
  for (double t = spec.window_start_s; t < spec.window_end_s - 1e-9; t += frame_s) {
    run_until(t);
    const Eigen::Matrix4d now = sim.head().true_left_camera_pose();
    const FramePairFlow pair = frame_pair_flow(prev, now, k, wall_x);
    flow += pair.px;
    floor += pair.floor.px;
    const Eigen::Matrix3d dR = prev.topLeftCorner<3, 3>().transpose() * now.topLeftCorner<3, 3>();
    turned += Eigen::AngleAxisd(dR).angle();
    prev = now;
    ++frames;
  }
  if (frames > 0) {
    r.wall_flow_px = flow / frames;
    r.floor_px = floor / frames;
    r.camera_speed_deg_s = turned / frames / frame_s * 180.0 / std::numbers::pi;
  }
  record_limits(sim.head().joints(), r);
  return r;
}

}  // namespace

std::vector<SlipResult> run_slip(const ExperimentSpec& spec, const RunOptions& options) {
  std::vector<SlipResult> out;
  for (const Condition& c : spec.conditions) out.push_back(run_condition_slip(spec, c, options));
  const double base = out.front().wall_flow_px;
  for (SlipResult& r : out) {
    if (!r.condition.baseline() && base > 0.0) r.reduction_pct = 100.0 * (1.0 - r.wall_flow_px / base);
    r.floor_multiple = floor_multiple(r.wall_flow_px, r.floor_px);
    r.achievable_share_pct = achievable_share_pct(base, r.wall_flow_px, r.floor_px);
  }
  return out;
}

}  // namespace gazestab::experiments
