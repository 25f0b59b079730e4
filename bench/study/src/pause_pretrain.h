// Synthetic pretraining with tracker pauses, and its fine-tuning on the recorded folds (issue 13).
//
// The recorded tracker pauses where ours never does: when the ball is slow or stalls at the image
// edge it emits nothing for 10-600 ms (dT std 2.7-5.6 ms on the recorded folds, 1.05 ms on the
// synthetic throws). A network pretrained without pauses, and normalised by the synthetic dT
// spread, sees such a pause as a 30-150 sigma input and its predictions break there (validation
// windows with a pause: 38 px fine-tuned against 18 px recorded-only), which costs more than
// pretraining gains elsewhere (3.5 against 5.6 px on the windows without one). Inserting pauses
// into the synthetic throws before pretraining fixes the failure at its cause.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/learn/seq2seq_model.h"
#include "evtraj/core/learn/window.h"
#include "evtraj/core/track/track.h"
#include "evtraj/study/config.h"
#include "stages.h"

namespace evtraj::study {

struct PauseOptions {
  // Mean number of pauses per throw (Poisson). Default 1.5; 0 leaves the track as it is.
  double per_throw = 1.5;
  // Pause durations, log-uniform in [min_ms, max_ms]. Defaults 10 and 500 ms.
  double min_ms = 10;
  double max_ms = 500;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
};

// The pauses of a study: recorded.finetune.pauses (per_throw 0 by default: no pause rows; 1.5,
// 10 and 500 ms were chosen on the recorded folds' validation throws, never their test throws).
PauseOptions PausesOf(const BenchConfig& config);
// {"per_throw", "min_ms", "max_ms"}: in stage keys and results.json.
nlohmann::json PausesJson(const PauseOptions& options);

// `track` with pauses: at each pause, a sample index in [1, size) drawn uniformly, every sample
// from there on is delayed by the pause (the ball stays where it was meanwhile). Positions are
// unchanged; values fixed by `seed` alone. Tracks of fewer than 2 samples are returned as they are.
Track AddTrackerPauses(const Track& track, const PauseOptions& options, uint64_t seed);

// Synthetic pretraining with pauses for training seed `seed`: the run's sampled synthetic throws
// (w.sampled), each with pauses (seed derived from `seed` and the throw), windowed and split as
// the synthetic run, trained with the study's training options. Model in <dir>/model.
StageOutput PausePretrainStage(const StageContext& context, const StageOutput& tracked,
                               const std::string& recorded_hash, const RunWindows& w,
                               uint64_t seed);

// Recorded fold `fold`: each pause-pretrained model fine-tuned on the fold's training throws at
// recorded.finetune.pauses.learning_rate (the epoch kept, possibly 0, chosen on its validation
// throws), and as many models trained on the fold's recorded throws alone (the training seeds;
// the first is `recorded_fold`'s own model, RecordedStage). Each row is its ensemble's mean
// prediction: "ensemble_pause_pretrained_finetuned" and "ensemble_trained_on_recorded".
// The mean of the models' predictions on `set`, scored as every stage scores one model:
// {"lstm": score}.
nlohmann::json ScoreEnsemble(const BenchConfig& c, const std::vector<Seq2SeqModel>& models,
                             const WindowSet& set);

StageOutput PauseFineTuneStage(const StageContext& context,
                               const std::vector<StageOutput>& pretrained,
                               const StageOutput& recorded_fold, const std::string& recorded_hash,
                               const RunWindows& w, int fold);

}  // namespace evtraj::study
