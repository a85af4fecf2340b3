// gazestab-identify-sweep: identification on simulated plants drawn per seed.
//   gazestab-identify-sweep [[--config] FILE] [--spread 0.3] [--seeds 1-10] [--out-dir DIR]
// Per seed: the plant drawn with sim::draw_plant (what `gazestab-slip --plant-spread` draws),
// `gazestab identify`'s run and fits on it, one line per parameter (drawn, identified, error,
// within the tolerance: 10 %, dead times and the sensing latency 3 ms), and the worst
// error per parameter over the seeds. With --out-dir, two settings files per seed for
// gazestab-slip: plant-N-identified.toml (the drawn plant in [sim.plant], the identified model)
// and plant-N-matched.toml (the same plant, the model = the plant; sensing latency = the
// configured one + the plant's extra IMU latency); both take the drawn torso time constant (the
// torso is not identified). Exit 1 when a seed's run is refused, 2 on a refused argument or
// settings file.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "app/identify.hpp"
#include "app/settings.hpp"
#include "sim/sim_transport.hpp"
#include "app/settings_paths.hpp"
#include "common/cli.hpp"
#include "common/input_error.hpp"

namespace {

using gazestab::app::IdentifyReport;

struct Parameter {
  const char* key;     ///< the [estimation] key (or a name)
  double drawn;        ///< in the key's unit
  double identified;
  bool absolute;       ///< tolerance in the unit (ms) rather than relative
};

std::vector<Parameter> parameters(const gazestab::sim::SimParams& p, const IdentifyReport& r,
                                  double configured_latency_s) {
  return {
      {"model_neck_gain", p.neck.gain, r.neck_gain.value, false},
      {"model_neck_natural_period_ms", 1e3 * p.neck.Tw_s, 1e3 * r.neck_natural_period_s.value, false},
      {"model_neck_damping", p.neck.zeta, r.neck_damping.value, false},
      {"model_neck_dead_time_ms", 1e3 * p.neck.dead_time_s, 1e3 * r.neck_dead_time_s.value, true},
      {"model_eye_gain", p.eyes.gain, r.eye_gain.value, false},
      {"model_eye_natural_period_ms", 1e3 * p.eyes.Tw_s, 1e3 * r.eye_natural_period_s.value, false},
      {"model_eye_damping", p.eyes.zeta, r.eye_damping.value, false},
      {"model_eye_dead_time_ms", 1e3 * p.eyes.dead_time_s, 1e3 * r.eye_dead_time_s.value, true},
      {"model_sensing_latency_ms", 1e3 * (configured_latency_s + p.imu_extra_latency_s),
       1e3 * r.sensing_latency_s.value, true},
  };
}

double error_of(const Parameter& q) {
  return q.absolute ? q.identified - q.drawn : (q.identified - q.drawn) / q.drawn;
}
bool within(const Parameter& q) { return std::abs(error_of(q)) <= (q.absolute ? 3.0 : 0.10); }

std::string plant_section(const gazestab::sim::SimParams& p) {
  return fmt::format(
      "[sim.plant]\nneck_gain = {:.6f}\nneck_natural_period_ms = {:.6f}\nneck_damping = {:.6f}\n"
      "neck_dead_time_ms = {:.6f}\neye_gain = {:.6f}\neye_natural_period_ms = {:.6f}\n"
      "eye_damping = {:.6f}\neye_dead_time_ms = {:.6f}\ntorso_time_constant_ms = {:.6f}\n"
      "imu_extra_latency_ms = {:.6f}\n",
      p.neck.gain, 1e3 * p.neck.Tw_s, p.neck.zeta, 1e3 * p.neck.dead_time_s, p.eyes.gain,
      1e3 * p.eyes.Tw_s, p.eyes.zeta, 1e3 * p.eyes.dead_time_s, 1e3 * p.torso.tau_s,
      1e3 * p.imu_extra_latency_s);
}

void write_configs(const std::filesystem::path& dir, std::uint64_t seed, const std::string& config,
                   const gazestab::sim::SimParams& p, const std::vector<Parameter>& params) {
  std::filesystem::create_directories(dir);
  for (const bool identified : {true, false}) {
    std::string s = fmt::format("include = \"{}\"\n\n{}\n[estimation]\n",
                                std::filesystem::absolute(config).string(), plant_section(p));
    // The torso is not identified (identify keeps it still): both models take the drawn one.
    s += fmt::format("model_torso_time_constant_s = {:.6f}\n", p.torso.tau_s);
    for (const auto& q : params) {
      if (std::string_view(q.key).starts_with("model_")) {
        s += fmt::format("{} = {:.6f}\n", q.key, identified ? q.identified : q.drawn);
      }
    }
    std::ofstream(dir / fmt::format("plant-{}-{}.toml", seed, identified ? "identified" : "matched")) << s;
  }
}

/// "N" or "N-M" -> [N, M]; refused otherwise.
std::pair<std::uint64_t, std::uint64_t> seed_range(const std::string& seeds) {
  const auto dash = seeds.find('-');
  std::uint64_t first = 0, last = 0;
  if (!CLI::detail::lexical_cast(seeds.substr(0, dash), first) ||
      !CLI::detail::lexical_cast(dash == std::string::npos ? seeds : seeds.substr(dash + 1), last) || last < first) {
    throw gazestab::InputError("--seeds must be N or N-M with N <= M, not '" + seeds + "'");
  }
  return {first, last};
}

int sweep(const std::string& config, double spread, const std::string& seeds, const std::string& out_dir) {
  const auto [first, last] = seed_range(seeds);
  auto settings = gazestab::app::load_settings(config);
  settings.sim.torso_motion = "none";
  std::map<std::string, std::pair<double, std::uint64_t>> worst;
  std::vector<std::string> order;
  int failures = 0;
  fmt::print("seed parameter drawn identified error ok\n");
  for (std::uint64_t seed = first; seed <= last; ++seed) {
    const auto plant = gazestab::sim::draw_plant(gazestab::app::to_sim_params(settings, 0), spread, seed);
    gazestab::sim::SimTransport transport(settings.robot, plant, seed, gazestab::sim::TorsoScript{});
    std::atomic<bool> stop{false};
    IdentifyReport r;
    try {
      r = gazestab::app::identify(settings, transport, true, stop);
    } catch (const gazestab::app::IdentifyRefused& e) {
      fmt::print("{} refused: {}\n", seed, e.what());
      ++failures;
      continue;
    }
    for (const auto& why : r.distrust) fmt::print("{} not trusted: {}\n", seed, why);
    const auto params = parameters(plant, r, settings.controller.estimation.model.sensing_latency_s);
    for (const auto& q : params) {
      const double e = error_of(q);
      fmt::print("{} {} {:.4f} {:.4f} {}{:.2f}{} {}\n", seed, q.key, q.drawn, q.identified, e >= 0 ? "+" : "",
                 q.absolute ? e : 100 * e, q.absolute ? " ms" : " %", within(q) ? "yes" : "NO");
      if (!worst.contains(q.key)) order.push_back(q.key);
      auto& w = worst[q.key];
      if (std::abs(e) >= std::abs(w.first)) w = {e, seed};
    }
    if (!out_dir.empty()) write_configs(out_dir, seed, config, plant, params);
  }
  fmt::print("\nworst error per parameter over seeds {}:\n", seeds);
  for (const auto& key : order) {
    const auto& [e, seed] = worst[key];
    const bool absolute = key.ends_with("_ms") && key.find("natural_period") == std::string::npos;
    fmt::print("  {:<30} {}{:.2f}{} (seed {})\n", key, e >= 0 ? "+" : "", absolute ? e : 100 * e,
               absolute ? " ms" : " %", seed);
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gazestab identify on simulated plants drawn per seed: identified vs drawn", "gazestab-identify-sweep"};
  gazestab::cli::apply(app, "gazestab-identify-sweep");
  std::string config = gazestab::app::default_settings_file("sim.toml").string(), seeds = "1-10", out_dir;
  double spread = 0.3;
  gazestab::cli::add_config(app, config, "runtime settings (transport = \"sim\")");
  app.add_option("--spread", spread, "draw_plant's spread (a fraction)")->check(gazestab::cli::finite_in(0.0, 0.5, ""));
  app.add_option("--seeds", seeds, "N or N-M");
  app.add_option("--out-dir", out_dir, "write plant-N-identified.toml and plant-N-matched.toml here");
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;
  return gazestab::cli::run("gazestab-identify-sweep", [&] { return sweep(config, spread, seeds, out_dir); });
}
