// The recorded k-fold sections of a study: the sim-to-real table and Fig. 5a on recorded data,
// every LSTM row trained once per training seed and pooled over (seed, fold).
//
// The stages they run (RecordedStage, RecordedSweepStage, the pause stages) train with the first
// training seed of their config; a further seed is the same stage under the study's config with
// that seed alone, so the first seed's stages keep their cache keys. Not a stage itself: no
// code hash, its edits reuse every cached stage.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/track/track.h"
#include "stages.h"

namespace evtraj::study {

// Sim-to-real on the recorded throws, k-fold by throw. `synthetic_runs` are the main run's
// trainings of the first data set, one per training seed in config order: seed j's recorded-only,
// mixed and fine-tuned models start from synthetic_runs[j]. Rows are pooled over (seed, fold);
// the baselines (no seed) over folds. The paper's claims are appended to `comparisons`.
nlohmann::json SimToReal(const StageContext& context,
                         const std::vector<StageOutput>& synthetic_runs,
                         const std::string& recorded_hash, const RunWindows& main,
                         nlohmann::json* timings, nlohmann::json* comparisons);

// The pause-pretraining rows of `gap` (SimToReal's table), when recorded.finetune.pauses is on:
// each seed's pause-pretrained model fine-tuned on each fold, scored alone
// ("pause_pretrained_finetuned", over (seed, fold) as the other rows) and as the mean prediction
// of the seeds' models beside the same-size ensemble of recorded-only models; with comparisons.
// Also "trained_on_synthetic_with_pauses": each pause-pretrained model alone on each fold's test
// throws, before any fine-tuning (a synthetic-only model whose tracks pause as the recorded
// tracker's do). `pretrained` is PausePretrained's.
void AddPauseRows(const StageContext& context, const std::vector<StageOutput>& pretrained,
                  const StageOutput& synthetic_run, const std::string& recorded_hash,
                  const RunWindows& main, nlohmann::json* gap, nlohmann::json* timings,
                  nlohmann::json* comparisons);

// One pause pretraining per training seed (PausePretrainStage), when recorded.finetune.pauses is
// on and the study has recorded throws; empty otherwise.
std::vector<StageOutput> PausePretrained(const StageContext& context, const StageOutput& tracked,
                                         const std::string& recorded_hash, const RunWindows& main,
                                         nlohmann::json* timings);

// The pause-pretrained models' scores on every recorded throw, pooled over the seeds (each stage
// scores its model on the main run's recorded windows); null when `pretrained` is empty.
nlohmann::json PausedOnRecorded(const std::vector<StageOutput>& pretrained,
                                const BenchConfig& config);

// Fig. 5a trained and tested on the recorded throws (k-fold): each run once per training seed and
// fold, its scores pooled over them.
nlohmann::json RecordedSweep(const StageContext& context, const std::vector<Track>& recorded,
                             const std::string& recorded_hash, nlohmann::json* timings);

}  // namespace evtraj::study
