// A study's results as typed data: what results.json holds, read back field by field, so that the
// report formats named fields (and a results.json of another shape is an error naming the field)
// instead of subscripting a JSON blob. RunStudy writes results.json; ParseStudyResults reads it.
// Every field has a default, so that optional sections (recorded data, baselines, seeds) may be
// absent; `has_*` flags tell which are there.
#pragma once

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace evtraj::study {

// A bootstrap interval over test throws (core/learn/stats.h IntervalToJson).
struct IntervalResult {
  double value = NAN;
  double ci_low = NAN;
  double ci_high = NAN;
  double level = NAN;
  int throws = 0;
};

// A figure over seeds or folds (SeedSummaryToJson): n = 1 for a single evaluation.
struct SpreadResult {
  double mean = NAN;
  double std = 0;
  double min = NAN;
  double max = NAN;
  double median = NAN;
  int n = 0;
  std::vector<double> per_seed;
};

// One window type's errors (free flight, bounce ahead, bounce in input).
struct WindowTypeResult {
  int windows = 0;
  int throws = 0;
  IntervalResult spatial_rmse_px;  // value NAN when there are no windows of the type
  IntervalResult temporal_rmse_ms;
};

// The per-window-type summary of one evaluation (ErrorStatsToJson).
struct ErrorStatsResult {
  IntervalResult spatial_rmse_px;
  IntervalResult temporal_rmse_ms;
  int windows = 0;
  std::map<std::string, WindowTypeResult> by_window_type;
};

// One predictor's score on one test set: RMSE figures (the mean over seeds or folds when
// `over` is set), their spread, the interval of the RMSE pooled over evaluations, and by type.
struct ScoreResult {
  double spatial_rmse_px = NAN;
  double temporal_rmse_ms = NAN;
  double final_spatial_rmse_px = NAN;
  double final_temporal_rmse_ms = NAN;
  int windows = 0;
  int evaluations = 0;
  std::map<std::string, SpreadResult> over;      // metric -> spread; empty: one evaluation
  std::map<std::string, IntervalResult> pooled;  // "spatial", "temporal"
  ErrorStatsResult stats;                        // windows 0 when absent
  // The std over seeds or folds of `metric`, 0 for one evaluation.
  double Spread(const std::string& metric) const;
  // The interval of the spatial RMSE: pooled over evaluations, else of the one evaluation.
  const IntervalResult* SpatialInterval() const;
};

struct RateResult {
  double mean_hz = NAN;
  double median_instant_hz = NAN;
  double std_hz = NAN;
  int64_t samples = 0;
  int trajectories = 0;
};

// One run of the sweep (a sampling, w_in, w_out) with its scores per test set and predictor.
struct RunResult {
  std::string label;
  std::string strategy;  // "spatial" or "fixed"
  double parameter = NAN;
  int w_in = 0;
  int w_out = 0;
  RateResult rates;
  std::string skipped;                      // why a recorded fold sweep run was skipped ("" = not)
  std::map<std::string, ScoreResult> test;  // predictor -> score
  std::map<std::string, ScoreResult> recorded;  // the synthetic model on all recorded throws
  const ScoreResult* Score(const std::string& set, const std::string& predictor) const;
};

// Table 1: one row per strategy (raw tracker output, then each spatial D).
struct RateRowResult {
  std::string strategy;  // "raw" or "spatial"
  double D_px = 0;
  double mean_hz = NAN;
  double std_hz = NAN;
  double paper_mean_hz = 0;  // 0: the paper has no figure
  double paper_std_hz = 0;
  int64_t trajectories = 0;
};
struct RateTableResult {
  std::string dataset;
  std::vector<RateRowResult> rows;
};
struct RatesResult {
  RateTableResult synthetic;
  RateTableResult recorded;  // rows empty without recorded data
};

// A distribution's quantiles (median [p10, p90]) over trajectories or arcs.
struct QuantilesResult {
  double median = NAN;
  double p10 = NAN;
  double p90 = NAN;
  int n = 0;
};

// Per-trajectory shape statistics of a set (core/track/track_shape.h).
struct ShapeResult {
  int trajectories = 0;
  std::map<std::string, QuantilesResult> fields;  // "duration_s", "bounces", ...
};

// One fidelity statistic, synthetic vs recorded, with its KS test and, when they differ, the
// physical effect to look at.
struct FidelityRowResult {
  std::string statistic;
  std::string unit;
  QuantilesResult synthetic;
  QuantilesResult recorded;
  double ks_p = NAN;
  double ks_statistic = NAN;
  std::string missing;
};
struct FidelityResult {
  int synthetic_trajectories = 0;
  int recorded_trajectories = 0;
  std::vector<FidelityRowResult> rows;
};

// Sim-to-real over the recorded folds: each model's score pooled over (training seed, fold).
struct SimToRealFoldResult {
  int fold = 0;
  double finetune_learning_rate = NAN;          // the first seed's; NAN: no fine-tuning
  std::vector<double> finetune_learning_rates;  // one per training seed (empty: one seed)
};
// sim_to_real.excess_by_throw (excess_by_throw.h): per statistic, the rank association of the
// recorded throws' value, and of its distance from the synthetic median, with log(A / B).
struct ThrowAssociationResult {
  double rho = NAN, ci_low = NAN, ci_high = NAN, p = NAN, p_holm = NAN;
  int throws = 0;
};
struct ExcessRowResult {
  std::string statistic;
  std::string unit;
  double synthetic_median = NAN;
  ThrowAssociationResult value, distance;
};
struct ExcessByThrowResult {
  std::string a, b;
  int throws = 0;
  std::vector<ExcessRowResult> rows;  // empty: not in the results
};
// sim_to_real.along_the_track: the recorded-only and synthetic-only models' pooled spatial RMSE
// on the first windows of each recorded track (its entry) and on the rest.
struct AlongTheTrackResult {
  int entry_windows_per_track = 0;  // 0: not in the results
  int64_t entry_windows = 0, rest_windows = 0;
  std::map<std::string, double> entry_rmse_px, rest_rmse_px, all_rmse_px;  // model -> px
  double entry_share_of_synthetic_excess = NAN;
};
struct SimToRealResult {
  std::string label;
  ExcessByThrowResult excess_by_throw;
  AlongTheTrackResult along_the_track;
  size_t training_seeds = 1;  // the LSTM rows' seeds (results made before seeds had them: 1)
  std::vector<SimToRealFoldResult> folds;
  std::map<std::string, ScoreResult> models;  // "trained_on_recorded", ..., "ballistic"
};

// One of the paper's comparisons as a paired test over the same throws.
struct ComparisonResult {
  std::string name;
  std::string a;
  std::string b;
  std::string verdict;
  int throws = 0;
  bool tested = false;  // false: too few common throws (`note` says so)
  std::string note;
  IntervalResult difference;  // pooled RMSE of a - b
  double wilcoxon_p = NAN;
  // per throw: on how many A's RMSE is lower (-1: not in the results), the median of A / B
  int a_better_throws = -1;
  double median_ratio = NAN;
  // each side's pooled RMSE over the compared throws (NAN: results made before they had it)
  double pooled_a = NAN;
  double pooled_b = NAN;
};

struct TrackSummaryResult {
  bool has_tracker_error = false;
  double tracker_error_mean_px = NAN;
  double tracker_error_p95_px = NAN;
};

// The main run's tracks cut at tracking losses (sampling.max_gap_ms; results.json
// "tracking_losses", absent when the study cuts nothing).
struct TrackingLossSide {
  int64_t throws = 0;
  int64_t throws_cut = 0;
  int64_t stretches = 0;
  int64_t windows = 0;        // the main run's windows, flips excluded, with the cuts
  int64_t windows_uncut = 0;  // the same sampled and windowed whole
};
struct TrackingLossResult {
  double max_gap_ms = 0;
  TrackingLossSide synthetic;
  bool has_recorded = false;
  TrackingLossSide recorded;
};

struct StudyResults {
  std::string program_version;
  std::string main_run;
  std::map<std::string, std::vector<std::string>> figures;  // "fig4a", "fig4b", "fig5a" -> labels
  std::map<std::string, RunResult> runs;
  std::map<std::string, RunResult> recorded_fig5a;  // empty without recorded data
  RatesResult rates;
  bool has_shapes = false;
  ShapeResult synthetic_shape;
  ShapeResult recorded_shape;  // trajectories 0 without recorded data
  bool has_fidelity = false;
  FidelityResult fidelity;
  bool has_sim_to_real = false;
  SimToRealResult sim_to_real;
  std::vector<ComparisonResult> comparisons;
  TrackSummaryResult track;
  bool has_tracking_losses = false;
  TrackingLossResult tracking_losses;
  std::map<std::string, double> timings_s;
  // The end-point section as written by endpoint_stages.cc (null when off): its own schema.
  nlohmann::json endpoint;

  const RunResult& Run(const std::string& label) const;
};

// Reads results.json's content. Throws evtraj::Error naming the field that is missing or of the
// wrong type.
StudyResults ParseStudyResults(const nlohmann::json& results);

}  // namespace evtraj::study
