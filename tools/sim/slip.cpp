#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

#include "sim/lockstep.hpp"
#include "camera/camera.hpp"
#include "camera/scene.hpp"
#include "experiments.hpp"

namespace gazestab::experiments {
namespace {

constexpr int kGridColumns = 7;
constexpr int kGridRows = 5;

/// Mean displacement, px, of the wall points seen on a grid over eq 17's region from `before`
/// when seen from `after`.
double wall_flow(const Eigen::Matrix4d& before, const Eigen::Matrix4d& after,
                 const camera::Intrinsics& k, double wall_x_root) {
  const double border = 20.0;
  const Eigen::Matrix3d R0 = before.topLeftCorner<3, 3>();
  const Eigen::Vector3d o0 = before.topRightCorner<3, 1>();
  const Eigen::Matrix3d R1 = after.topLeftCorner<3, 3>();
  const Eigen::Vector3d o1 = after.topRightCorner<3, 1>();
  double sum = 0.0;
  for (int i = 0; i < kGridColumns; ++i) {
    for (int j = 0; j < kGridRows; ++j) {
      const double u = border + i * (k.width - 2.0 * border) / (kGridColumns - 1);
      const double v = border + j * (k.height - 2.0 * border) / (kGridRows - 1);
      const Eigen::Vector3d ray = R0 * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d p = o0 + ((wall_x_root - o0.x()) / ray.x()) * ray;
      const Eigen::Vector3d p1 = R1.transpose() * (p - o1);
      sum += std::hypot(k.fx * p1.x() / p1.z() + k.cx - u, k.fy * p1.y() / p1.z() + k.cy - v);
    }
  }
  return sum / (kGridColumns * kGridRows);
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
  double turned = 0.0;
  int frames = 0;
  for (double t = spec.window_start_s; t < spec.window_end_s - 1e-9; t += frame_s) {
    run_until(t);
    const Eigen::Matrix4d now = sim.head().true_left_camera_pose();
    flow += wall_flow(prev, now, k, wall_x);
    const Eigen::Matrix3d dR = prev.topLeftCorner<3, 3>().transpose() * now.topLeftCorner<3, 3>();
    turned += Eigen::AngleAxisd(dR).angle();
    prev = now;
    ++frames;
  }
  if (frames > 0) {
    r.wall_flow_px = flow / frames;
    r.camera_speed_deg_s = turned / frames / frame_s * 180.0 / std::numbers::pi;
  }
  return r;
}

}  // namespace

std::vector<SlipResult> run_slip(const ExperimentSpec& spec, const RunOptions& options) {
  std::vector<SlipResult> out;
  for (const Condition& c : spec.conditions) out.push_back(run_condition_slip(spec, c, options));
  const double base = out.front().wall_flow_px;
  for (SlipResult& r : out) {
    if (!r.condition.baseline() && base > 0.0) r.reduction_pct = 100.0 * (1.0 - r.wall_flow_px / base);
  }
  return out;
}

}  // namespace gazestab::experiments
