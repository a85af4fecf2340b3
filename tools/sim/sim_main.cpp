// gazestab-sim: the paper's experiments in simulation (tools/sim/experiments.hpp).
//   gazestab-sim --exp A --seed 1 --out results/a1 --json results/a1.json [--ideal] [--plant-spread F]
//                [--floor-frames] [[--config] FILE]
// Writes DIR/optflow.csv, DIR/optflow.png (eq 17), DIR/optflow_authors.png (the authors'
// metric), DIR/sample_<condition>_{pair,flow}.png for the baseline and the best condition, and
// the JSON summary; a progress line on stderr. Besides each condition's optFl it prints the
// camera-free measure of the same frames (gazestab-slip's wall-point motion), its rotation-only
// floor (per frame, the least motion any orientation of the camera at its true position leaves:
// tools/sim/wall_flow.hpp), the motion as a multiple of the floor and the share of the
// achievable reduction (baseline - floor) reached; with --floor-frames the same for eq 17, on
// frames rendered from the floor's orientation (one more render and Farneback per frame). Exit 1 on a write error, 2 on a refused argument or
// settings file.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "experiments.hpp"
#include "report.hpp"
#include "app/settings_paths.hpp"
#include "common/cli.hpp"
#include "common/input_error.hpp"

int main(int argc, char** argv) {
  namespace ex = gazestab::experiments;
  CLI::App app{"Run one of the paper's experiments (A, B) or C in lockstep simulation.", "gazestab-sim"};
  gazestab::cli::apply(app, "gazestab-sim");
  std::string exp_name;
  std::uint64_t seed = 1;
  std::string out_dir;
  std::string json_file;
  bool ideal = false;
  bool floor_frames = false;
  std::string config = gazestab::app::default_settings_file("sim.toml").string();
  int threads = 2;
  int supersample = 2;
  double noise = 1.0;
  double plant_spread = 0.0;
  app.add_option("--exp", exp_name, "experiment: A | B | C")->required();
  app.add_option("--seed", seed, "plant, scene and push seed");
  app.add_option("--out", out_dir, "output directory (created)")->required();
  app.add_option("--json", json_file, "summary JSON file")->required();
  app.add_flag("--ideal", ideal, "turn every plant imperfection off");
  app.add_flag("--floor-frames", floor_frames,
               "also render each frame's rotation-only floor frame for eq 17's floor (+50 % CPU time)");
  app.add_option("--plant-spread", plant_spread,
                 "draw each plant parameter from the seed within +-F of [sim.plant] (as gazestab-slip)")
      ->check(gazestab::cli::finite_in(0.0, 0.9, ""));
  gazestab::cli::add_config(app, config, "runtime settings (the simulated robot and controller)");
  app.add_option("--threads", threads, "conditions run in parallel")->check(CLI::Range(1, 64));
  app.add_option("--supersample", supersample, "camera rays per pixel side")->check(CLI::Range(1, 8));
  app.add_option("--noise", noise, "camera sensor noise, grey levels (sigma)")
      ->check(gazestab::cli::finite_in(0.0, 255.0, "grey levels"));
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;

  ex::Experiment id{};
  if (!ex::parse_experiment(exp_name, id)) {
    return gazestab::cli::refuse("gazestab-sim", "--exp must be A, B or C, not '" + exp_name + "'");
  }
  return gazestab::cli::run("gazestab-sim", [&] {
    ex::RunOptions options;
    options.settings = gazestab::app::load_settings(config);
    if (const std::string why = ex::ignored_setting(
            options.settings, gazestab::app::load_settings(gazestab::app::default_settings_file("sim.toml").string()));
        !why.empty()) {
      throw gazestab::InputError(config + ": " + why);
    }
    options.seed = seed;
    options.ideal = ideal;
    options.floor_frames = floor_frames;
    options.plant_spread = plant_spread;
    options.threads = threads;
    options.supersample = supersample;
    options.sensor_noise = noise;
    const ex::ExperimentSpec spec = ex::make_experiment(id, seed);
    int last_pct = -1;
    std::size_t last_conditions = 0;
    options.progress = [&](std::size_t conditions, std::size_t frames, std::size_t total) {
      const int pct = total > 0 ? static_cast<int>(100 * frames / total) : 100;
      if (pct == last_pct && conditions == last_conditions) return;
      last_pct = pct;
      last_conditions = conditions;
      std::fprintf(stderr, "\r %s: %zu/%zu conditions, %3d %%", ex::to_string(id), conditions,
                   spec.conditions.size(), pct);
      std::fflush(stderr);
    };
    const ex::ExperimentResult result = ex::run_experiment(spec, options);
    std::fprintf(stderr, "\n");

    const std::filesystem::path dir(out_dir);
    std::filesystem::create_directories(dir);
    bool ok = ex::write_csv(result, dir / "optflow.csv");
    ok = cv::imwrite((dir / "optflow.png").string(), ex::plot(result, false)) && ok;
    ok = cv::imwrite((dir / "optflow_authors.png").string(), ex::plot(result, true)) && ok;
    ok = ex::save_samples(result, dir) && ok;
    const std::filesystem::path json_path(json_file);
    if (json_path.has_parent_path()) std::filesystem::create_directories(json_path.parent_path());
    std::ofstream json(json_path);
    json << ex::to_json(result, options);
    json.close();
    ok = static_cast<bool>(json) && ok;
    if (!ok) {
      throw std::runtime_error(fmt::format("cannot write the outputs ({}, {})", out_dir, json_file));
    }
    fmt::print("Exp {} seed {}{}: {:.0f} s\nplant: {}\n", ex::to_string(id), seed, ideal ? " (ideal)" : "",
               result.wall_time_s, ex::describe_plant(ex::plant_params(options)));
    fmt::print("{:<20} {:>10} {:>10} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}{}\n", "condition", "optFl", "authors",
               "red %", "red_a %", "wall", "floor_w", "x floor", "share %",
               floor_frames ? fmt::format(" {:>8} {:>8} {:>8}", "floor_17", "x floor", "share %") : "");
    for (const auto& c : result.conditions) {
      fmt::print("{:<20} {:>10.4f} {:>10.4f} {:>9.1f} {:>9.1f} {:>8.4f} {:>8.4f} {:>8.2f} {:>8.1f}{}{}\n",
                 ex::condition_name(c.condition), c.optfl_mean, c.optfl_authors_mean, c.reduction_pct,
                 c.reduction_authors_pct, c.wall_flow_px, c.wall_floor_px, c.wall_floor_multiple,
                 c.wall_achievable_pct,
                 floor_frames ? fmt::format(" {:>8.4f} {:>8.2f} {:>8.1f}", c.optfl_floor_mean, c.floor_multiple,
                                            c.achievable_share_pct)
                              : "",
                 c.safe_cycles > 0 ? fmt::format("  (controller safe for {} cycles)", c.safe_cycles) : "");
    }
    const ex::Comparisons p = ex::compare(result);
    fmt::print("mean reduction {:.1f} %, kFF over iFB {:.1f} points, neck+eyes over eyes {:.1f} points\n",
               p.mean_reduction_pct, p.kff_over_ifb_pct, p.neck_eyes_over_eyes_pct);
    return 0;
  });
}
