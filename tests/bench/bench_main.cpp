// Speed and memory targets as side-by-side ratios measured in one run (the machines are shared
// and noisy, so no absolute time is asserted): each target compares two benchmarks of this run,
// taking the fastest of several repetitions of each.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <map>
#include <random>
#include <string>
#include <string_view>

#include "cycle_replay.hpp"
#include "kinematics/kdl_reference.hpp"
#include "loop/control_channel.hpp"
#include "sim/lockstep.hpp"
#include "app/settings.hpp"
#include "xsens_mt/mt_data.hpp"
#include "xsens_mt/mt_frame.hpp"
#include "xsens_mt/mt_parser.hpp"
#include "config/robot_loader.hpp"

namespace gazestab {
namespace {

const RobotDescription& robot() {
  static const RobotDescription r = load_robot_description(GAZESTAB_SOURCE_DIR "/config/robots/icub-v2.toml");
  return r;
}

std::vector<kin::JointVector> poses(std::size_t n) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<kin::JointVector> out(n);
  for (auto& q : out) {
    for (int i = 0; i < kNumJoints; ++i) q(i) = u(rng);
    q(index(Joint::eyes_vergence)) = 0.1 + std::abs(q(8));
  }
  return out;
}

void BM_Kinematics_Gazestab(benchmark::State& state) {
  const auto qs = poses(256);
  const kin::HeadKinematics kinematics(robot());
  kin::HeadKinematicsData data;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kin::compute(kinematics, qs[i++ & 255], data));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Kinematics_Gazestab);

void BM_Kinematics_Kdl(benchmark::State& state) {
  const auto qs = poses(256);
  kin::test::KdlHead kdl("icub-v2");
  kin::test::KdlHeadResult result;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kdl.compute(qs[i++ & 255], result));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Kinematics_Kdl);

sim::TorsoScript exp_a_torso() {
  sim::TorsoScript script;
  script.self_motion = true;
  return script;
}

/// The simulated head (config/sim.toml) 4.5 s into Exp A's torso motion: stabilizing.
struct StabilizingHead {
  app::Settings s = app::load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml");
  sim::LockstepSim sim{s.robot, s.controller, app::to_sim_params(s, 0), 1, exp_a_torso()};
  StabilizingHead() { sim.run_until(4.5); }
};

/// One control period of the loop against the simulated head (plant + transport + controller).
void BM_Cycle_ControllerAndPlant(benchmark::State& state) {
  StabilizingHead head;
  for (auto _ : state) benchmark::DoNotOptimize(head.sim.step());
  state.counters["controller_bytes"] = sizeof(loop::GazeController);
}
BENCHMARK(BM_Cycle_ControllerAndPlant);

/// What the control socket adds to each cycle in the control thread: the requests applied (none
/// changed, as in nearly every cycle) and the state published.
void BM_ControlChannel_ApplyAndPublish(benchmark::State& state) {
  StabilizingHead head;
  loop::ControlChannel channel({true, head.s.controller.estimation.source, 0, 0});
  for (auto _ : state) {
    channel.apply(head.sim.controller());
    channel.publish(head.sim.controller());
  }
  state.counters["state_bytes"] = sizeof(loop::ControlState);
}
BENCHMARK(BM_ControlChannel_ApplyAndPublish);
/// One controller cycle alone (decode, estimation, stabilizer, encode; no plant) on 5 s of
/// recorded inputs of a stabilizing fused neck+eyes run (cycle_replay.hpp).
void BM_Cycle_Controller(benchmark::State& state) {
  bench::CycleReplay replay(4.5, 500);
  if (replay.stabilizing_cycles() != replay.cycles() || !replay.replay_matches()) {
    state.SkipWithError("the recorded window is not stabilizing, or its replay differs");
    return;
  }
  for (auto _ : state) {
    if (replay.at_window_end()) {
      state.PauseTiming();
      replay.restart();
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(replay.cycle());
  }
  state.counters["controller_bytes"] = sizeof(loop::GazeController);
}
BENCHMARK(BM_Cycle_Controller);

/// The plant alone over the same period, to separate the controller's share.
void BM_Cycle_PlantOnly(benchmark::State& state) {
  const auto s = app::load_settings(GAZESTAB_SOURCE_DIR "/config/sim.toml");
  sim::TorsoScript script;
  script.self_motion = true;
  sim::SimTransport transport(s.robot, app::to_sim_params(s, 0), 1, script);
  const auto period = static_cast<std::int64_t>(1e9 / s.controller.rate_hz);
  std::int64_t t = 0;
  std::array<hal::CanFrame, loop::HeadIo::kMaxFramesPerCycle> frames{};
  std::array<std::uint8_t, 256> bytes{};
  std::int64_t rx_ns = 0;
  for (auto _ : state) {
    t += period;
    transport.advance_to(t);
    benchmark::DoNotOptimize(transport.can_receive_batch(frames));
    benchmark::DoNotOptimize(transport.imu_read(bytes, rx_ns));
  }
}
BENCHMARK(BM_Cycle_PlantOnly);

std::vector<std::uint8_t> mt_stream(std::size_t frames) {
  const auto layout = xsens::mtdata_layout(xsens::OUTPUTMODE_CALIB, xsens::OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT);
  std::vector<std::uint8_t> stream;
  std::array<std::uint8_t, 64> payload{};
  std::array<std::uint8_t, 80> frame{};
  xsens::MtSample sample;
  for (std::size_t i = 0; i < frames; ++i) {
    sample.counter = static_cast<std::uint16_t>(i);
    sample.gyr = {0.01F, -0.02F, 0.5F};
    const auto n = xsens::encode_mtdata(sample, layout, payload);
    const auto m = xsens::build_frame(xsens::Mid::MTData, std::span(payload.data(), n), frame);
    stream.insert(stream.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(m));
  }
  return stream;
}

/// The MT parser and decoder over a calibrated + counter stream, vs a plain copy of the bytes.
void BM_MtParse(benchmark::State& state) {
  const auto stream = mt_stream(1000);
  const auto layout = xsens::mtdata_layout(xsens::OUTPUTMODE_CALIB, xsens::OUTPUTSETTINGS_TIMESTAMP_SAMPLECNT);
  for (auto _ : state) {
    xsens::MtParser parser(xsens::MAXSHORTDATALEN);
    xsens::MtDataDecoder decoder(layout);
    xsens::MtMessage message;
    xsens::MtSample sample;
    for (std::size_t at = 0; at < stream.size(); at += 256) {
      parser.feed(std::span(stream).subspan(at, std::min<std::size_t>(256, stream.size() - at)));
      while (parser.next(message)) benchmark::DoNotOptimize(decoder.decode(message, sample));
    }
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(stream.size()));
}
BENCHMARK(BM_MtParse);

/// Collects the fastest repetition of every benchmark, or its median where only the aggregates
/// are reported (--benchmark_report_aggregates_only).
class Collector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& run : runs) {
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type != Run::RT_Iteration && !median) continue;
      const double ns = run.GetAdjustedCPUTime();
      auto [it, fresh] = best_ns.try_emplace(run.run_name.function_name, ns);
      if (!fresh) it->second = std::min(it->second, ns);
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> best_ns;
};

struct Target {
  const char* what;
  const char* fast;
  const char* slow;
  double min_ratio;  ///< slow / fast must be at least this
};

}  // namespace
}  // namespace gazestab

namespace gazestab {
namespace {

/// `--replay-cycles=N`: N cycles of BM_Cycle_Controller's replay and nothing else, for an
/// instruction count per cycle under callgrind (tools/perf/callgrind-cycle.sh).
int replay_cycles(std::uint64_t n) {
  bench::CycleReplay replay(4.5, 500);
  for (std::uint64_t i = 0; i < n; ++i) {
    if (replay.at_window_end()) replay.restart();
    benchmark::DoNotOptimize(replay.cycle());
  }
  fmt::print("replayed cycles {} (stabilizing {} of {}, replay {})\n", replay.replayed(),
             replay.stabilizing_cycles(), replay.cycles(),
             replay.replay_matches() ? "matches the recording" : "DIFFERS from the recording");
  return replay.replay_matches() ? 0 : 1;
}

}  // namespace
}  // namespace gazestab

int main(int argc, char** argv) {
  using namespace gazestab;
  const std::string_view replay_flag = "--replay-cycles=";
  if (argc == 2 && std::string_view(argv[1]).starts_with(replay_flag)) {
    return replay_cycles(std::stoull(argv[1] + replay_flag.size()));
  }
  benchmark::Initialize(&argc, argv);
  Collector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  // Measured on the 2-core development VM (loaded): KDL 12.5x slower than the prepared chains
  // (issue 14's goal 10x; 4.4x before them). The control channel's apply + publish: 71 ns of CPU
  // against an 8.3 us cycle (116x) at load 5-6. The asserted targets keep a margin for shared
  // machines.
  const Target targets[] = {
      {"fixed-size analytic kinematics vs KDL", "BM_Kinematics_Gazestab", "BM_Kinematics_Kdl", 6.0},
      {"a cycle vs the control channel's apply + publish (under 5 % of a cycle)",
       "BM_ControlChannel_ApplyAndPublish", "BM_Cycle_ControllerAndPlant", 20.0},
  };
  int passed = 0, failed = 0;
  for (const auto& t : targets) {
    const double fast = collector.best_ns[t.fast];
    const double slow = collector.best_ns[t.slow];
    if (!(fast > 0) || !(slow > 0)) {  // filtered out
      ++failed;
      fmt::print("FAIL: {}: not measured ({} and {} did not both report a run)\n", t.what, t.fast, t.slow);
      continue;
    }
    const double ratio = slow / fast;
    const bool ok = ratio >= t.min_ratio;
    (ok ? passed : failed)++;
    fmt::print("{}: {}: {:.2f}x (target >= {:.1f}x)\n", ok ? "PASS" : "FAIL", t.what, ratio, t.min_ratio);
  }
  const double cycle = collector.best_ns["BM_Cycle_ControllerAndPlant"];
  const double plant = collector.best_ns["BM_Cycle_PlantOnly"];
  fmt::print("controller share of a 10 ms cycle: {:.1f} us of compute ({:.2f} % of the period); "
             "GazeController is {} bytes\n",
             (cycle - plant) / 1e3, (cycle - plant) / 1e7 * 100.0, sizeof(loop::GazeController));
  // Issue 14's goals, reported and not asserted (the machines are shared): 10x (15x) KDL, and
  // one controller cycle alone within 1 us (the kinematics + 30 %).
  const double kin = collector.best_ns["BM_Kinematics_Gazestab"];
  const double controller = collector.best_ns["BM_Cycle_Controller"];
  fmt::print("goals: kinematics {:.2f}x faster than KDL (goal 10x, aim 15x); one controller cycle "
             "{:.0f} ns (goal 1000 ns), {:.2f}x the kinematics (aim 1.3x)\n",
             kin > 0 ? collector.best_ns["BM_Kinematics_Kdl"] / kin : 0.0, controller,
             kin > 0 ? controller / kin : 0.0);
  fmt::print("{} passed, {} failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
