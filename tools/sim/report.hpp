// Outputs of gazestab-sim: the optFl time series (CSV), the plot (PNG, drawn with OpenCV, like
// the paper's figures 6, 7 and 9), sample frame pairs with their flow (figures 4 and 5), and the
// JSON summary. Tools code: allocates, writes files.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>

#include "experiments.hpp"

namespace gazestab::experiments {

/// t_s (s since the motion started), then one column of eq-17 optFl per condition, then one
/// of the authors' metric per condition (suffix _authors), then, when the run rendered them
/// (RunOptions::floor_frames), one of eq 17's rotation-only floor per condition (suffix _floor).
/// Returns false on a write error.
bool write_csv(const ExperimentResult& result, const std::filesystem::path& file);

/// The format: {"experiment", "seed", "conditions": [{"source", "control",
/// "optfl_mean", "optfl_authors_mean", "reduction_pct", ..., the camera-free measure and its
/// floor "wall_flow_px", "wall_floor_px", "wall_floor_multiple", "wall_achievable_pct", and eq
/// 17's floor "optfl_floor_mean", "floor_multiple", "achievable_share_pct" (null unless the run
/// rendered it)}], ...} plus the run's settings and
/// the paper's comparisons, and the simulated plant (plant_json) the run used. Baselines have
/// control "none".
std::string to_json(const ExperimentResult& result, const RunOptions& options);

/// The optFl(t) curves, one panel per control (eyes only, neck+eyes, full; Exp B: one panel),
/// baseline dashed blue, kFF green, iFB red, fused magenta, as the paper's figures.
cv::Mat plot(const ExperimentResult& result, bool authors_metric = false);

/// DIR/sample_<name>_pair.png (the two frames side by side) and DIR/sample_<name>_flow.png (the
/// second frame with the eq-17 flow field, one arrow every 5 px), for the baseline and for the
/// condition with the lowest optfl_mean. Returns false on a write error.
bool save_samples(const ExperimentResult& result, const std::filesystem::path& dir);

/// The condition with the lowest optfl_mean among the non-baseline ones (nullptr if none).
const ConditionResult* best_condition(const ExperimentResult& result);

}  // namespace gazestab::experiments
