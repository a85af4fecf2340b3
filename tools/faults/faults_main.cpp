// gazestab-faults: the soak driver (issue 12, Deliver 8), run by tools/soak.sh inside
// tools/vcan.sh:
//   gazestab-faults soak --minutes M [--seed S] [--kinds a,b,...] --daemon EXE --boards EXE
//                        --mtx EXE --robot FILE --work-dir DIR [--config] config/gazestab.toml
// Exit 0 when the soak passed, 1 when it did not (the report says why), 2 on bad usage or a
// set-up failure (docs/cli.md).
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <string>

#include "common/cli.hpp"
#include "soak.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Fault injection against the gazestab daemon on vcan0", "gazestab-faults"};
  gazestab::cli::apply(app, "gazestab-faults");
  app.require_subcommand(1);
  gazestab::faults::SoakOptions o;
  std::string kinds;
  auto* soak = app.add_subcommand("soak", "the daemon at 1 kHz with random faults; prints the report");
  soak->add_option("--minutes", o.minutes, "how long, min")->required()->check(gazestab::cli::finite_in(0.01, 1e4, "min"));
  soak->add_option("--seed", o.seed, "the random faults' seed (printed; the same seed, the same draw)");
  soak->add_option("--kinds", kinds, "comma-separated fault kinds (default: all)");
  soak->add_option("--daemon", o.daemon_exe, "gazestab")->required();
  soak->add_option("--boards", o.boards_exe, "gazestab-boards")->required();
  soak->add_option("--mtx", o.mtx_exe, "gazestab-mtx")->required();
  soak->add_option("--robot", o.robot_file, "robot description")->required()->check(CLI::ExistingFile);
  gazestab::cli::add_config(*soak, o.base_settings, "the settings to start from")->required()->check(CLI::ExistingFile);
  soak->add_option("--work-dir", o.work_dir, "settings and the processes' stderr")->required()->check(CLI::ExistingDirectory);
  if (const auto status = gazestab::cli::parse(app, argc, argv)) return *status;
  for (std::size_t at = 0; !kinds.empty() && at != std::string::npos;) {
    const auto comma = kinds.find(',', at);
    o.kinds.push_back(kinds.substr(at, comma == std::string::npos ? comma : comma - at));
    at = comma == std::string::npos ? comma : comma + 1;
  }
  for (const auto& k : o.kinds) {
    const auto& all = gazestab::faults::soak_fault_kinds();
    if (std::find(all.begin(), all.end(), k) == all.end()) {
      return gazestab::cli::refuse("gazestab-faults", "--kinds: unknown fault kind '" + k + "'");
    }
  }
  const char* path = std::getenv("GAZESTAB_VCAN_PATH");
  const std::string p = path == nullptr ? "" : path;
  o.slowdown = p == "tcg" || p == "uml" ? 2.0 : 1.0;  // as tests/common/vcan_path.hpp
  return gazestab::cli::run("gazestab-faults", [&] { return gazestab::faults::run_soak(o); });
}
