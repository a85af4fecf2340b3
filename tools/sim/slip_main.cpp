// gazestab-slip: the experiments' conditions without the camera, for sweeps over seeds.
//   gazestab-slip --exp B --seeds 1-10 [--plant-spread 0.3] [--ideal] [[--config] FILE] [--json FILE]
// One line per seed and condition, flushed as it is measured: seed, condition, mean wall-point
// image motion (px/frame), its reduction against the baseline (%), the true camera's angular
// speed (deg/s), the cycles the controller spent safe (commands zero) in the window, then the
// rotation-only floor (px/frame: per frame, the least wall-point motion any orientation of the
// camera at its true position leaves, tools/sim/wall_flow.hpp), the motion as a multiple of it
// and the share of the achievable reduction (baseline - floor) reached (%), then the plant's
// neck and eye joints against their limits from the start: the 1 ms steps any was held at one
// and the least distance any came to one (deg). With
// --plant-spread a "# plant" line per seed gives the plant drawn for it. Exit 1 when a file cannot
// be written, 2 on a refused argument or settings file.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "experiments.hpp"
#include "app/settings_paths.hpp"
#include "common/cli.hpp"
#include "common/input_error.hpp"

namespace ex = gazestab::experiments;

namespace {

std::string json_number(double x, int decimals) {
  return std::isfinite(x) ? fmt::format("{:.{}f}", x, decimals) : "null";
}

std::string seed_json(std::uint64_t seed, const ex::RunOptions& options,
                      const std::vector<ex::SlipResult>& results) {
  std::string s = fmt::format("    {{\"seed\": {}, \"plant\": {}, \"conditions\": [", seed,
                              ex::plant_json(ex::plant_params(options)));
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    s += fmt::format("{}\n      {{\"condition\": \"{}\", \"wall_flow_px\": {:.4f}, \"reduction_pct\": {:.2f}, "
                     "\"camera_deg_s\": {:.3f}, \"safe_cycles\": {}, \"floor_px\": {:.4f}, "
                     "\"floor_multiple\": {}, \"achievable_pct\": {}, \"limit_steps\": {}, "
                     "\"min_room_deg\": {:.3f}}}",
                     i == 0 ? "" : ",", ex::condition_name(r.condition), r.wall_flow_px, r.reduction_pct,
                     r.camera_speed_deg_s, r.safe_cycles, r.floor_px, json_number(r.floor_multiple, 3),
                     json_number(r.achievable_share_pct, 2), r.limit_steps, r.min_room_deg);
  }
  return s + "]}";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Experiments A, B, C without the camera: image motion of wall points per condition.", "gazestab-slip"};
  gazestab::cli::apply(app, "gazestab-slip");
  std::string exp_name;
  std::string seeds_text = "1";
  bool ideal = false;
  double plant_spread = 0.0;
  std::string config = gazestab::app::default_settings_file("sim.toml").string();
  std::string json_file;
  app.add_option("--exp", exp_name, "experiment: A | B | C")->required();
  app.add_option("--seeds", seeds_text, "seeds: N, N-M, or a comma list of them (1,3,5 or 1-10,20)");
  app.add_option("--plant-spread", plant_spread,
                 "draw each plant parameter per seed within +-F of [sim.plant] (dead times +-F x 37 ms; "
                 "the extra IMU latency drawn in 0..20 ms, replacing [sim.plant]'s)")
      ->check(gazestab::cli::finite_in(0.0, 0.9, ""));
  app.add_flag("--ideal", ideal, "turn every plant imperfection off");
  gazestab::cli::add_config(app, config, "runtime settings (the simulated robot and controller)");
  app.add_option("--json", json_file, "also write every result and drawn plant here");
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;

  ex::Experiment exp{};
  if (!ex::parse_experiment(exp_name, exp)) {
    return gazestab::cli::refuse("gazestab-slip", "--exp must be A, B or C, not '" + exp_name + "'");
  }
  const auto seeds = ex::parse_seeds(seeds_text);
  if (!seeds) {
    return gazestab::cli::refuse("gazestab-slip",
                                 "--seeds must be N, N-M or a comma list of them (1-20, 1,3,5), not '" + seeds_text + "'");
  }
  return gazestab::cli::run("gazestab-slip", [&] {
    ex::RunOptions options;
    options.settings = gazestab::app::load_settings(config);
    if (const std::string why = ex::ignored_setting(
            options.settings, gazestab::app::load_settings(gazestab::app::default_settings_file("sim.toml").string()));
        !why.empty()) {
      throw gazestab::InputError(config + ": " + why);
    }
    options.ideal = ideal;
    options.plant_spread = plant_spread;
    std::string json = fmt::format("{{\n  \"experiment\": \"{}\",\n  \"plant_spread\": {},\n  \"ideal\": {},\n  \"seeds\": [\n",
                                   ex::to_string(exp), plant_spread, ideal ? "true" : "false");
    fmt::print("seed condition wall_flow_px reduction_pct camera_deg_s safe_cycles floor_px floor_multiple "
               "achievable_pct limit_steps min_room_deg\n");
    for (std::size_t i = 0; i < seeds->size(); ++i) {
      options.seed = (*seeds)[i];
      if (plant_spread > 0.0) fmt::print("# plant seed {}: {}\n", options.seed, ex::describe_plant(ex::plant_params(options)));
      const auto results = ex::run_slip(ex::make_experiment(exp, options.seed), options);
      for (const auto& r : results) {
        fmt::print("{} {} {:.3f} {:.1f} {:.2f} {} {:.4f} {:.2f} {:.1f} {} {:.3f}\n", options.seed,
                   ex::condition_name(r.condition), r.wall_flow_px, r.reduction_pct, r.camera_speed_deg_s,
                   r.safe_cycles, r.floor_px, r.floor_multiple, r.achievable_share_pct, r.limit_steps,
                   r.min_room_deg);
      }
      std::fflush(stdout);
      json += seed_json(options.seed, options, results) + (i + 1 < seeds->size() ? ",\n" : "\n");
    }
    if (!json_file.empty()) {
      std::ofstream out(json_file);
      out << json << "  ]\n}\n";
      if (!out) throw std::runtime_error(gazestab::cli::os_error("cannot write " + json_file));
    }
    return 0;
  });
}
