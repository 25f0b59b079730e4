// Bench configs (bench/<name>.json): what one `evtraj bench` study runs. Every field is
// documented in bench/README.md; defaults below are the paper's values (Monforte et al. 2020).
// Loading is strict: an unknown key, a wrong type or an out-of-range value is an evtraj::Error
// naming the file, the JSON path and what was expected.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/track/tracker.h"
#include "evtraj/emulator/emulation.h"

namespace evtraj::study {

struct DatasetConfig {
  // Throws simulated (the paper's 250).
  int throws = 250;
  // Global seed of the throws (per-throw seeds derive from it).
  uint64_t seed = 1;
  // Dataset seeds: the study simulates, emulates and tracks one data set per seed (other throws,
  // the same split by index) and trains each run on each of them with every training seed, so
  // that the spread of a figure includes the data's. Default: [seed]. The first one alone feeds
  // sim-to-real, the recorded sweep, the end-point section and Fig. 3.
  std::vector<uint64_t> seeds;
  // Add each throw's x-flipped copy (250 -> 500 trajectories).
  bool flips = true;
  // Worker threads for simulate, emulate and track.
  int threads = 2;

  int trajectories() const { return flips ? 2 * throws : throws; }
  // `seeds`, or [seed] when none were given.
  std::vector<uint64_t> AllSeeds() const {
    return seeds.empty() ? std::vector<uint64_t>{seed} : seeds;
  }
};

// The split by trajectory. Given as counts (of trajectories, flips included; the paper's
// 470/20/10) or as fractions summing to 1; a throw and its flip share a split.
struct SplitConfig {
  bool fractions = false;
  double train = 470;
  double validation = 20;
  double test = 10;

  // Fractions of the trajectories, whatever form was given.
  double train_fraction() const;
  double validation_fraction() const;
};

struct EmulationConfig {
  // true: render, emulate the ATIS and run the tracker on the events; false: use the projected
  // ground truth as the tracker output (fast, no renderer).
  bool enabled = true;
  // Renderer, frame timing and pixel model, field for field as emulator::EmulationOptions and
  // `evtraj emulate` (JSON: "renderer", "timing": {...}, "pixel": {...}; options_json.h). The
  // pixel model's seed derives from dataset.seed per throw.
  emulator::EmulationOptions options;
};

struct WindowsConfig {
  // The main window lengths (samples): the paper's 20 in, 45 out.
  int w_in = 20;
  int w_out = 45;
  // Fig. 4a: w_out values at w = w_in; Fig. 4b: w_in values at w_out. Empty = skip the figure.
  std::vector<int> w_out_sweep;
  std::vector<int> w_in_sweep;
  // The spatial step the window sweeps sample with (the paper's D = 2 px).
  double sweep_d_px = 2;
  // How many of training.seeds the runs only Fig. 4's sweeps use are trained with (the first
  // ones; 0 = all). Fig. 4 chooses window lengths, it tests none of the paper's comparisons, and
  // its 10 extra runs would otherwise cost more than all of Fig. 5a at the paper's scale.
  int sweep_seeds = 0;
};

struct SamplingConfig {
  // Spatial steps D (px) for Table 1 and Fig. 5a.
  std::vector<double> spatial_d_px{2, 4, 6, 8, 10, 12};
  // Fixed-rate periods F (ms) for Fig. 5a, chosen to span the spatial rates.
  std::vector<double> fixed_f_ms{3, 5, 10, 15, 20, 30};
  // Fig. 5a compares strategies over the same time windows: each sampling's w_in and w_out are
  // these durations times its mean rate (the paper's ≈90 ms in, ≈200 ms out).
  double input_window_ms = 90;
  double output_window_ms = 200;
  // How the spatial sampler places its samples on the tracker output: "crossing" (at the D-px
  // crossing, interpolated: samples exactly D apart, as a sampler on an event-rate tracker) or
  // "first-past" (the first tracker point at >= D px: overshoots by up to one tracker step).
  std::string spatial_mode = "crossing";
  // A tracker output step longer than this (ms) is a tracking loss (the ball left the image or
  // was occluded): the track is cut there, each stretch is sampled on its own and no window spans
  // two. 0 = never cut (the former behaviour: a crossing or fixed-rate sampler interpolates
  // straight across the gap, inventing samples that nobody observed).
  double max_gap_ms = 0;
};

struct TrainingConfig {
  int epochs = 200;
  int batch = 128;
  // Adam step size.
  double learning_rate = 0.01;
  // LSTM hidden units (encoder and decoder).
  int hidden = 25;
  // Decoder input scheme: "repeat", "ar" or "zeros".
  std::string decoder = "repeat";
  uint64_t seed = 1;
  // Training seeds (initial weights and shuffles): each run is trained once per seed and every
  // LSTM figure is reported as mean ± std over them, per-seed values kept. Default: [seed].
  // The split by trajectory keeps `seed`, so every seed sees the same test throws.
  std::vector<uint64_t> seeds;
  int threads = 2;

  // `seeds`, or [seed] when none were given.
  std::vector<uint64_t> AllSeeds() const {
    return seeds.empty() ? std::vector<uint64_t>{seed} : seeds;
  }
};

// How figures carry their uncertainty (core/learn/stats.h): bootstrap intervals over test throws
// and paired tests of the paper's comparisons.
struct StatisticsConfig {
  // Bootstrap resamples, confidence level and seed of the intervals.
  int resamples = 2000;
  double level = 0.95;
  uint64_t seed = 1;
  // Significance level of the paired tests' verdicts.
  double alpha = 0.05;
};

struct BaselinesConfig {
  // Evaluate constant velocity and ballistic-with-bounce beside the LSTM.
  bool enabled = true;
  // Ballistic bounce restitution (vertical image speed ratio), [0, 1].
  double restitution = 0.8;
};

struct RecordedConfig {
  // "auto" (default): use the recorded set when `path` exists; "on": required; "off".
  std::string mode = "auto";
  // Resolved: whether the study uses the recorded trajectories.
  bool enabled = false;
  // As written in the file, and resolved against the config's folder.
  std::string path_text = "../../shared/recorded/trajectories";
  std::filesystem::path path;
  // Optional list of recorded file names (one per line, '#' comments) that the scene was never
  // calibrated on (scenes/recorded_holdout.txt): the k-fold comparisons are repeated on those
  // throws alone, since the other throws were seen by the calibration. As written, and resolved.
  std::string holdout_text;
  std::filesystem::path holdout;
  // k-fold cross-validation by throw on the recorded trajectories (k >= 2): every recorded throw
  // is tested once; recorded tables report mean ± std over folds.
  int folds = 5;
  // Optional: the folds given as lists of recorded file names (one list file per fold, as
  // `holdout`; every recorded throw in exactly one), e.g. by recording session or by the blocks a
  // scene was calibrated without, instead of the seeded shuffle: then a recorded-only model is
  // trained on the same throws the scene was calibrated on. `folds` becomes their number. As
  // written, and resolved against the config's folder.
  std::vector<std::string> fold_lists_text;
  std::vector<std::filesystem::path> fold_lists;
  // Resolved when the config is read, from fold_lists and the recorded folder (FoldOfThrows,
  // recorded_lists.h): throw i's fold; empty = the seeded shuffle.
  std::vector<int32_t> fold_of_throw;
  // Optional: the only folds (0-based) whose trainings run (empty = all): a study per held-out
  // group, e.g. one per calibration block, trains only that block's fold.
  std::vector<int> only_folds;
  // Whether fold k's stages run (only_folds).
  bool RunsFold(int k) const;
  // false: the synthetic runs are still scored on every recorded throw, but the k-fold trainings
  // on recorded throws (the sim-to-real table and the recorded Fig. 5a) are skipped; at the
  // paper's scale they take longer than the whole synthetic sweep.
  bool cross_validation = true;
  // Fraction of the recorded throws carved from each fold's training part for validation.
  double validation_fraction = 0.1;
  // Synthetic pretrain -> recorded fine-tune: Adam's candidate learning rates and the epochs
  // (0 = training.epochs). One fine-tune per rate; the rate and the epoch kept (the pretrained
  // weights themselves count as epoch 0) are chosen on the fold's validation throws, never on its
  // test throws. Small rates keep more of the pretraining, large ones adapt more; which wins
  // depends on how close the synthetic data is, so it is measured, not assumed.
  std::vector<double> finetune_learning_rates = {0.01, 0.003, 0.001};
  int finetune_epochs = 0;
  // Pretraining with tracker pauses (bench/study/src/pause_pretrain.cc): the recorded tracker
  // pauses (ball slow, stalled at the image edge: dT of 10-600 ms) where ours never does, and a
  // network pretrained without pauses, normalised by the synthetic dT spread (~1 ms), breaks on
  // them. One synthetic pretraining per training seed on tracks with pauses inserted (Poisson
  // `pauses_per_throw` per throw, log-uniform in [pause_min_ms, pause_max_ms], the ball still),
  // each fine-tuned on the fold at `pause_learning_rate`; rows: each model alone, and their mean
  // prediction beside the same-size ensemble trained on recorded only. 0 pauses (the default) =
  // no such rows: they cost a pretraining per seed and a fine-tune per seed and fold.
  double finetune_pauses_per_throw = 0;
  double finetune_pause_min_ms = 10;
  double finetune_pause_max_ms = 500;
  double finetune_pause_learning_rate = 0.001;
};

// End-point prediction (issue 16; bench/study/src/endpoint_stages.cc): where and when the ball
// ends, at every sample, on the synthetic test throws and the recorded throws (k-fold).
struct EndPointConfig {
  // Run the section (default off: it trains several models per recorded fold).
  bool enabled = false;
  // The direct model: input samples and LSTM state size.
  int w_in = 20;
  int hidden = 25;
  // Its training (Adam with training.learning_rate and training.batch); 0 = training.epochs.
  int epochs = 0;
  // Fixed-rate period (ms) compared with the main run's spatial D (Fig. 5a for the end point).
  double compare_fixed_f_ms = 5;
};

struct BenchConfig {
  // Names results/<name>/.
  std::string name;
  // The file it was read from ("" when parsed from text).
  std::filesystem::path source;
  // The scene file, as written and resolved against the config's folder.
  std::string scene_text;
  std::filesystem::path scene;
  DatasetConfig dataset;
  SplitConfig split;
  EmulationConfig emulation;
  // The tracker run on the emulated events (JSON "tracker": the fields of TrackerOptions, as
  // `evtraj track`).
  TrackerOptions tracker;
  // Optional (JSON "tracker_bias", a path like "scene"): a bias field of the recorded tracker
  // (`evtraj calibrate --fit-tracker-bias` writes it) added to every synthetic tracker point, so
  // that synthetic tracks carry the recorded tracker's static image-position bias. Empty: none.
  std::string tracker_bias_text;
  std::filesystem::path tracker_bias;
  WindowsConfig windows;
  SamplingConfig sampling;
  TrainingConfig training;
  BaselinesConfig baselines;
  RecordedConfig recorded;
  StatisticsConfig statistics;
  EndPointConfig endpoint;

  // This config with dataset.seed = `seed` (and no dataset.seeds): one data set's stages.
  BenchConfig ForDatasetSeed(uint64_t seed) const;

  // The training seeds of a run: all of training.seeds, or the first windows.sweep_seeds of them
  // for a run that only Fig. 4's window sweeps use.
  std::vector<uint64_t> RunSeeds(bool window_sweep_only) const;

  // The config as JSON (paths as written, every default filled in): for results.json and, with
  // the stage's own fields, for stage keys.
  nlohmann::json ToJson() const;
  // The emulation section: "enabled" beside the EmulationOptions fields.
  nlohmann::json EmulationJson() const;
};

// Parses config text; `source` names it in errors; relative paths resolve against `base_dir`.
BenchConfig ParseBenchConfig(const std::string& text, const std::string& source,
                             const std::filesystem::path& base_dir);

// Reads and parses a config file; relative paths resolve against the file's folder.
BenchConfig LoadBenchConfig(const std::filesystem::path& path);

}  // namespace evtraj::study
