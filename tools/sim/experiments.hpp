// The paper's experiments (sec. IV) in simulation: each condition (estimation source x control)
// runs the daemon's controller in lockstep with the simulated head (sim::LockstepSim, simulated
// time), the left camera is rendered at 50 frames/s from the plant's *true* pose, and optFl is
// computed on consecutive frames with both metrics (eq 17 and the authors' evaluator), beside
// the camera-free measure and its rotation-only floor (wall_flow.hpp).
//   A: the torso's own motion (Exp A waypoints, commanded on the bus, once).
//   B: an external push (band-limited random torso motion, unseen on the bus).
//   C: both at once (beyond the paper).
// Deterministic for a seed, whatever the number of worker threads. Tools code: allocates.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "app/settings.hpp"
#include "sim/lockstep.hpp"
#include "sim/sim_transport.hpp"
#include "estimation/estimator.hpp"
#include "stabilization/stabilizer.hpp"

namespace gazestab::experiments {

enum class Experiment : std::uint8_t { A, B, C };

/// "A", "B", "C".
const char* to_string(Experiment e) noexcept;
/// Parses "A"/"B"/"C" (case-insensitive); false if it is none of them.
bool parse_experiment(const std::string& text, Experiment& out) noexcept;

/// One session. Baseline = Source::none: the stabilizer's commands are zero (the head is still,
/// as in the paper's "no compensation" sessions); `law` is then irrelevant.
struct Condition {
  est::Source source = est::Source::none;
  stab::Law law = stab::Law::decoupled;
  /// The stabilization depth: the fixation point (the paper's objective) or the wall's depth
  /// along the gaze at the start (scene_depth_m: what the camera looks at).
  bool at_scene_depth = false;
  bool baseline() const noexcept { return source == est::Source::none; }
};

/// The wall's distance along the gaze of the simulated head at its initial pose (from the eyes'
/// midpoint, the nominal description), m: the depth of what the camera looks at.
double scene_depth_m(const RobotDescription& robot, const sim::SimParams& plant);

/// The control names: eyes | neck_eyes | full.
const char* control_name(stab::Law law) noexcept;
/// "baseline" for a baseline, else e.g. "kff_neck_eyes", at the scene's depth "kff_neck_eyes_wall".
std::string condition_name(const Condition& c);

struct ExperimentSpec {
  Experiment id = Experiment::A;
  std::vector<Condition> conditions;  ///< conditions[0] is the baseline
  sim::TorsoScript script;
  double window_start_s = 0.0;  ///< optFl is averaged over frames in [start, end), simulated s
  double window_end_s = 0.0;
  double sample_time_s = 0.0;   ///< the frame pair ending nearest this time is kept
};

/// The full experiment as in the issue: A = 9 conditions (baseline; kFF, iFB, fused x eyes,
/// neck+eyes; kFF, iFB x full), the Exp A waypoints once; B = baseline, iFB x eyes, neck+eyes, 20 s of a
/// +-10 deg push; C = baseline; kFF, iFB, fused x neck+eyes, eyes; A's waypoints with a +-5 deg
/// push. Then every neck+eyes and eyes condition again at the scene's depth. The push seed
/// derives from `seed`.
ExperimentSpec make_experiment(Experiment id, std::uint64_t seed);

/// Exp A's motion from rest to the end of the waypoint list, s (WaypointTorso's nominal
/// duration plus the deceleration tails).
double experiment_a_duration_s();

struct RunOptions {
  app::Settings settings;       ///< e.g. app::load_settings("config/sim.toml"); source/law overridden
  std::uint64_t seed = 1;       ///< plant (calibration error, IMU bias/noise), scene, sensor noise
  bool ideal = false;           ///< SimParams::ideal: every plant imperfection off
  /// > 0: the plant of settings' [sim.plant] spread per seed (sim::draw_plant); the controller's
  /// model stays [estimation] model_*.
  double plant_spread = 0.0;
  int supersample = 2;          ///< camera rays per pixel side
  double frame_rate_hz = 50.0;  ///< the evaluator's rate
  double sensor_noise = 1.0;    ///< grey levels (sigma) added to every frame; 0 = none
  /// Also render each frame pair's floor frame for eq 17's rotation-only floor (one more render
  /// and Farneback per frame: +50 % CPU time).
  bool floor_frames = false;
  int threads = 2;              ///< conditions run in parallel on this many threads
  /// Called from the calling thread about 4 times a second: conditions finished, frames done,
  /// frames in total.
  std::function<void(std::size_t conditions, std::size_t frames, std::size_t total)> progress;
};

struct ConditionResult {
  Condition condition;
  std::vector<double> t_s;            ///< end of each frame pair, s since the motion started
  std::vector<double> optfl;          ///< eq 17, px/frame
  std::vector<double> optfl_authors;  ///< the authors' evaluator, px/frame
  double optfl_mean = 0.0;
  double optfl_authors_mean = 0.0;
  double reduction_pct = 0.0;          ///< 100 (1 - optfl_mean / baseline's); 0 for the baseline
  double reduction_authors_pct = 0.0;  ///< the same with the authors' metric
  /// The camera-free measure of the same frame pairs (as SlipResult): the mean wall-point image
  /// motion, its rotation-only floor (wall_flow.hpp), the motion as a multiple of the floor and
  /// the share of the achievable reduction against the baseline's, %.
  double wall_flow_px = 0.0;
  double wall_floor_px = 0.0;
  double wall_floor_multiple = 0.0;
  double wall_achievable_pct = 0.0;
  /// With RunOptions::floor_frames, eq 17 between the previous true frame and the frame the
  /// camera would see at its true position turned as rotation_floor finds: eq 17's floor, per
  /// frame pair and its mean; optfl_mean as a multiple of it and the share of the achievable
  /// reduction (eq 17), %. Empty and NaN without.
  std::vector<double> optfl_floor;
  double optfl_floor_mean = 0.0;
  double floor_multiple = 0.0;
  double achievable_share_pct = 0.0;
  cv::Mat sample_prev, sample_next;    ///< the frame pair at spec.sample_time_s (CV_8UC1)
  double sample_t_s = 0.0;             ///< its end, s since the motion started
  std::uint64_t safe_cycles = 0;       ///< cycles in the window the controller zeroed its commands
};

struct ExperimentResult {
  ExperimentSpec spec;
  std::vector<ConditionResult> conditions;  ///< in spec order
  double wall_time_s = 0.0;
};

/// residual / floor; NaN when the floor is not positive.
double floor_multiple(double residual, double floor);
/// The share of the achievable reduction a condition reached, %: 100 (baseline - residual) /
/// (baseline - floor), its own floor (its camera's own translation); NaN when baseline <= floor.
double achievable_share_pct(double baseline, double residual, double floor);

/// Runs every condition of `spec`. Throws std::runtime_error if a worker fails.
ExperimentResult run_experiment(const ExperimentSpec& spec, const RunOptions& options);

/// options.settings with the condition's source and law (and, for the baseline, no hold).
app::Settings condition_settings(const RunOptions& options, const Condition& condition);

/// The simulated head of a run: the settings' plant, drawn per seed when options.plant_spread
/// > 0 (the same plant for every condition of a seed), ideal when options.ideal.
sim::SimParams plant_params(const RunOptions& options);

/// Steps `sim` until its clock reaches `t_ns`; each cycle ending after `window_start_ns` in which
/// the controller was safe (commands zero) adds one to `safe_cycles`.
void advance_counting_safe(sim::LockstepSim& sim, std::int64_t t_ns, std::int64_t window_start_ns,
                           std::uint64_t& safe_cycles);

/// The plant's numbers in one line: "neck K 0.978 Tw 16.0 ms zeta 0.286 Td 27.0 ms; eyes ...;
/// torso tau 50.0 ms; imu +0.0 ms, phase random".
std::string describe_plant(const sim::SimParams& p);
/// The same as a JSON object.
std::string plant_json(const sim::SimParams& p);

/// "1-20", "1,3,5", "7", "1-3,9": the seeds in order; empty when `text` is anything else
/// (a range backwards, a sign, a space, an empty item).
std::optional<std::vector<std::uint64_t>> parse_seeds(const std::string& text);

/// Why `settings` set something the experiments would ignore (they take the seed, the ideal flag,
/// the torso's motion, the source and the control from their own options), compared with the
/// experiments' default settings `reference`; empty when nothing is ignored.
std::string ignored_setting(const app::Settings& settings, const app::Settings& reference);

/// One condition alone (what each worker runs).
ConditionResult run_condition(const ExperimentSpec& spec, const Condition& condition,
                              const RunOptions& options,
                              const std::function<void()>& frame_done = {});

/// The camera-free measure (gazestab-slip, for sweeps over many seeds): at the same 50 Hz frame
/// times, the mean image motion of a 7x5 grid of points on the wall (eq 17's region, the points
/// where the first frame's rays meet the wall plane, reprojected from the second frame's pose)
/// and the true left camera's angular speed. Seconds per experiment instead of minutes; it
/// tracks eq 17 on this scene within about a point of reduction (docs/results.md).
struct SlipResult {
  Condition condition;
  std::uint64_t safe_cycles = 0;  ///< cycles in the window the controller zeroed its commands
  double wall_flow_px = 0.0;      ///< mean over frame pairs, px/frame
  double camera_speed_deg_s = 0.0;
  double reduction_pct = 0.0;     ///< of wall_flow_px against the baseline's
  /// The rotation-only floor (rotation_floor, wall_flow.hpp): per frame pair, the wall_flow the
  /// best orientation of the camera at its true position would leave; mean, px/frame.
  double floor_px = 0.0;
  double floor_multiple = 0.0;        ///< wall_flow_px / floor_px
  double achievable_share_pct = 0.0;  ///< achievable_share_pct(baseline's wall_flow_px, ...)
  /// The plant's head joints (neck and eyes) against their position limits from the start to the window's end:
  /// the 1 ms steps any of them was held at a limit, and the least distance any came to one, deg.
  std::uint64_t limit_steps = 0;
  double min_room_deg = 0.0;
};
std::vector<SlipResult> run_slip(const ExperimentSpec& spec, const RunOptions& options);

/// The paper's comparisons over the measured conditions (percentage points of reduction):
/// mean reduction over {kFF, iFB} x {eyes, neck+eyes} that are present; kFF minus iFB, averaged
/// over the controls; neck+eyes minus eyes, averaged over the sources. NaN when not measurable.
struct Comparisons {
  double mean_reduction_pct;
  double kff_over_ifb_pct;
  double neck_eyes_over_eyes_pct;
};
Comparisons compare(const ExperimentResult& result, bool authors_metric = false);

/// Finds a condition; nullptr if absent.
const ConditionResult* find(const ExperimentResult& result, est::Source source, stab::Law law);

}  // namespace gazestab::experiments
