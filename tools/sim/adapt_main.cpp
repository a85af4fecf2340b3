// gazestab-adapt: the neck model's online adaptation against time, for a convergence plot.
//   gazestab-adapt [[--config] FILE] [--source ifb] [--seconds 40] [--seed 1] [--push DEG] > adapt.csv
// Runs the controller in lockstep with the simulated head (Exp A's torso motion looped, or an
// Exp B push of --push deg, or both) with the settings' [estimation] model_adaptation (off: the
// configured model throughout, for comparison), and prints one CSV row per 0.1 s: time since the motion started, the adapted K, Tw, zeta, Td, the informative
// samples so far, and the true left camera's mean angular speed over the row's 0.1 s.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <Eigen/Geometry>

#include <numbers>
#include <string>

#include "app/settings.hpp"
#include "sim/lockstep.hpp"
#include "app/settings_paths.hpp"
#include "common/cli.hpp"

int main(int argc, char** argv) {
  namespace gs = gazestab;
  CLI::App app{"The neck model's online adaptation against time (CSV on stdout).", "gazestab-adapt"};
  gazestab::cli::apply(app, "gazestab-adapt");
  std::string config = gazestab::app::default_settings_file("sim.toml").string();
  std::string source = "ifb";
  double seconds = 40.0;
  std::uint64_t seed = 1;
  double push_deg = 0.0;
  bool no_self_motion = false;
  gazestab::cli::add_config(app, config, "runtime settings (the simulated robot and controller)");
  app.add_option("--source", source, "estimation source: kff | ifb | fused")
      ->check(CLI::IsMember({"kff", "ifb", "fused"}));
  app.add_option("--seconds", seconds, "motion, s")->check(gazestab::cli::finite_in(0.1, 3600.0, "s"));
  app.add_option("--seed", seed, "plant seed (calibration error, IMU bias and noise)");
  app.add_option("--push", push_deg, "an Exp B push of this amplitude, deg (0 = none)")
      ->check(gazestab::cli::finite_in(0.0, 45.0, "deg"));
  app.add_flag("--no-self-motion", no_self_motion, "no Exp A torso motion (with --push: Exp B)");
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;

  return gazestab::cli::run("gazestab-adapt", [&] {
    gs::app::Settings s = gs::app::load_settings(config);
    for (std::size_t i = 0; i < gs::est::kSourceNames.size(); ++i) {
      if (gs::est::kSourceNames[i] == source) s.controller.estimation.source = static_cast<gs::est::Source>(i);
    }
    s.controller.stabilization.law = gs::stab::Law::decoupled;
    gs::sim::TorsoScript script;
    script.self_motion = !no_self_motion;
    script.loop = true;
    script.push_amplitude_deg = push_deg;
    script.push_seed = seed * 7919u + 17u;
    gs::sim::LockstepSim sim(s.robot, s.controller, gs::app::to_sim_params(s, 0), seed, script);
    sim.run_until(script.start_delay_s);
    const auto& adaptation = sim.controller().estimator().adaptation();
    const auto& latency = sim.controller().estimator().latency();
    fmt::print("t_s,gain,natural_period_ms,damping,dead_time_ms,updates,camera_deg_s,"
               "latency_ms,latency_measured_ms,latency_correlation,latency_samples\n");
    constexpr double kRowS = 0.1;
    Eigen::Matrix4d prev = sim.head().true_left_camera_pose();
    for (double t = kRowS; t < seconds + 1e-9; t += kRowS) {
      double turned = 0.0;
      while (sim.time_s() < script.start_delay_s + t - 1e-9) {
        sim.step();
        const Eigen::Matrix4d now = sim.head().true_left_camera_pose();
        const Eigen::Matrix3d dR = prev.topLeftCorner<3, 3>().transpose() * now.topLeftCorner<3, 3>();
        turned += Eigen::AngleAxisd(dR).angle();
        prev = now;
      }
      const gs::SecondOrderResponse r = adaptation.response();
      fmt::print("{:.2f},{:.4f},{:.3f},{:.4f},{:.3f},{},{:.3f},{:.3f},{:.3f},{:.3f},{}\n", t, r.gain,
                 r.natural_period_s * 1e3, r.damping, r.dead_time_s * 1e3, adaptation.updates(),
                 turned / kRowS * 180.0 / std::numbers::pi, latency.latency_s() * 1e3,
                 latency.measured_s() * 1e3, latency.correlation(), latency.samples());
      std::fflush(stdout);
    }
    return 0;
  });
}
