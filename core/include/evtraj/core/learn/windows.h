// From sampled trajectories to LSTM examples (WindowSet, window.h): windows, normalisation, the
// paper's x-flip augmentation and the split by trajectory (Monforte et al. 2020, Sec. III).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "evtraj/core/events/event.h"
#include "evtraj/core/learn/window.h"
#include "evtraj/core/track/track.h"

namespace evtraj {

struct WindowOptions {
  // Input points per window (default 20, the paper's choice).
  int w_in = 20;
  // Predicted points per window (default 45, the paper's choice).
  int w_out = 45;

  void Validate() const;
};

// One window per sample i of each track that has w_in earlier points and w_out later ones
// (i in [w_in, n - 1 - w_out]): the asynchronous query made each time a new sample arrives.
//   input  k = 0..w_in-1:  point j = i - w_in + 1 + k as (u px, v px, (t_j - t_{j-1}) ms)
//   target k = 0..w_out-1: point j = i + 1 + k as (u px, v px, (t_j - t_i) ms, time of arrival)
// `ids` gives each track's id for WindowSet::trajectory (default: its index). Original units.
WindowSet MakeWindows(const std::vector<Track>& tracks, const WindowOptions& options,
                      std::span<const int32_t> ids = {});

// `a` followed by `b` (same w_in and w_out, both in original units), e.g. synthetic and recorded
// training windows. b's trajectory ids are shifted past a's largest, so ids stay unique; the
// normalisation is recomputed on the union.
WindowSet ConcatWindows(const WindowSet& a, const WindowSet& b);

// Per-channel mean and standard deviation (population) of the inputs and of the targets over all
// windows of `train` (original units). A channel with zero spread gets std 1.
Normalization ComputeNormalization(const WindowSet& train);

// Normalises inputs and targets in place with `normalization` (stored in the set). Throws if the
// set is already normalised.
void Normalize(WindowSet& set, const Normalization& normalization);
// Back to original units with the set's own normalisation. Throws if it is not normalised.
void Denormalize(WindowSet& set);
// The same on a prediction array [n][w_out][3] (target channels).
void NormalizePredictions(std::span<double> predictions, const Normalization& normalization);
void DenormalizePredictions(std::span<double> predictions, const Normalization& normalization);

// The normalisation as {"input_mean": [3], "input_std": [3], "target_mean": [3],
// "target_std": [3]}, to store with a dataset or a model; parsing errors name `source` and field.
nlohmann::json NormalizationToJson(const Normalization& normalization);
Normalization NormalizationFromJson(const nlohmann::json& json, const std::string& source);

// The paper's augmentation: the mirror image about the vertical axis, u -> width - 1 - u (pixel
// centres at integers, so pixel 0 and pixel width-1 swap).
Track FlipX(const Track& track, int width_px = kAtisWidthPx);

struct SplitOptions {
  // Fractions of the throws for training and validation; the rest is the test split. Defaults
  // give the paper's 470/20/10 of 500 trajectories (235/10/5 of 250 throws, each with its flip).
  double train_fraction = 0.94;
  double validation_fraction = 0.04;
  // Seed of the shuffle (core rng.h).
  uint64_t seed = 1;

  void Validate() const;
};

// Throw indices 0..count-1 in three disjoint sets covering them all, each sorted ascending.
// Rounded sizes: train = round(count * train_fraction), validation = round(count *
// validation_fraction), test = the rest.
struct Split {
  std::vector<int32_t> train;
  std::vector<int32_t> validation;
  std::vector<int32_t> test;
};
Split SplitThrows(size_t count, const SplitOptions& options);

struct KFoldOptions {
  // Number of folds k (default 5): each throw is in the test split of exactly one fold.
  int folds = 5;
  // Fraction of all throws carved from each fold's training folds for validation (rounded, at
  // most all of them); default 0.04 as SplitOptions.
  double validation_fraction = 0.04;
  // Seed of the fold assignment and of each fold's validation draw (core rng.h).
  uint64_t seed = 1;

  void Validate() const;
};

// k-fold cross-validation by throw: throw indices 0..count-1 shuffled (seeded) and dealt into k
// folds whose sizes differ by at most one; fold f's Split has test = fold f, validation =
// round(count * validation_fraction) throws drawn (seeded, per fold) from the other folds,
// train = the rest of the other folds. Each part sorted ascending; across folds every throw is
// tested exactly once. Flips follow their throw (BuildDataset below), so a throw and its flip
// always share a part. Deterministic for (count, options). Throws evtraj::Error on invalid
// options or count < folds. Thread-safe (pure).
std::vector<Split> KFoldThrows(size_t count, const KFoldOptions& options = {});

// The same with the folds given: throw i is in fold fold_of[i] (0..options.folds-1, each fold
// non-empty), e.g. by recording session (leave-one-session-out), so a test fold shares no session
// with its training throws. Validation drawn and parts sorted as KFoldThrows, which deals its
// shuffle into folds and calls this. Throws evtraj::Error naming the throw or the empty fold.
std::vector<Split> FoldsOf(std::span<const int32_t> fold_of, const KFoldOptions& options);

struct DatasetOptions {
  WindowOptions windows;
  SplitOptions split;
  // Add the x-flipped copy of each throw, in the same split as the original (default on).
  bool flip_x = true;
  // Image width for the flip, px (default kAtisWidthPx = 304).
  int width_px = kAtisWidthPx;

  void Validate() const;
};

// Windows of the three splits, in original units, each carrying the normalisation computed on
// the training split. WindowSet::trajectory is 2 * throw + (1 if the flipped copy).
struct Dataset {
  WindowSet train;
  WindowSet validation;
  WindowSet test;
  Split split;
};
Dataset BuildDataset(const std::vector<Track>& throws, const DatasetOptions& options = {});

// The same on a given split of throw indices (e.g. one fold of KFoldThrows); options.split is
// ignored. Throws evtraj::Error when an index is out of range or listed twice, or the training
// part yields no windows.
Dataset BuildDataset(const std::vector<Track>& throws, const Split& split,
                     const DatasetOptions& options = {});

// The same for throws given as stretches (SplitAtGaps, each sampled on its own): windows never
// span two stretches, and all of a throw's stretches (and their flips) share the throw's ids.
Dataset BuildDataset(const std::vector<std::vector<Track>>& throws, const Split& split,
                     const DatasetOptions& options = {});
Dataset BuildDataset(const std::vector<std::vector<Track>>& throws,
                     const DatasetOptions& options = {});

}  // namespace evtraj
