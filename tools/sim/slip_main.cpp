// gazestab-slip: the experiments' conditions without the camera, for sweeps over seeds.
//   gazestab-slip --exp B --seeds 1-10 [--ideal] [--config FILE]
// One line per seed and condition: seed, condition, mean wall-point image motion (px/frame),
// its reduction against the baseline (%), the true camera's angular speed (deg/s).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <string>

#include "experiments.hpp"

int main(int argc, char** argv) {
  namespace ex = gazestab::experiments;
  CLI::App app{"Experiments A, B, C without the camera: image motion of wall points per condition."};
  std::string exp_name;
  std::string seeds = "1";
  bool ideal = false;
  std::string config = GAZESTAB_DEFAULT_CONFIG;
  app.add_option("--exp", exp_name, "experiment: A | B | C")->required();
  app.add_option("--seeds", seeds, "a seed N or a range N-M");
  app.add_flag("--ideal", ideal, "turn every plant imperfection off");
  app.add_option("--config", config, "runtime settings (the simulated robot and controller)");
  CLI11_PARSE(app, argc, argv);

  ex::Experiment exp{};
  if (!ex::parse_experiment(exp_name, exp)) {
    std::fprintf(stderr, "gazestab-slip: --exp must be A, B or C, not '%s'\n", exp_name.c_str());
    return 1;
  }
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  try {
    const auto dash = seeds.find('-');
    first = std::stoull(seeds.substr(0, dash));
    last = dash == std::string::npos ? first : std::stoull(seeds.substr(dash + 1));
  } catch (const std::exception&) {
    std::fprintf(stderr, "gazestab-slip: --seeds must be N or N-M, not '%s'\n", seeds.c_str());
    return 1;
  }
  try {
    ex::RunOptions options;
    options.settings = gazestab::app::load_settings(config);
    options.ideal = ideal;
    fmt::print("seed condition wall_flow_px reduction_pct camera_deg_s\n");
    for (std::uint64_t seed = first; seed <= last; ++seed) {
      options.seed = seed;
      for (const auto& r : ex::run_slip(ex::make_experiment(exp, seed), options)) {
        fmt::print("{} {} {:.3f} {:.1f} {:.2f}\n", seed, ex::condition_name(r.condition),
                   r.wall_flow_px, r.reduction_pct, r.camera_speed_deg_s);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gazestab-slip: %s\n", e.what());
    return 1;
  }
  return 0;
}
