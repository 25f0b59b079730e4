// The stages of a study. Each is a function of typed inputs and a complete options value, run
// under the stage cache; its key (KeyOf) is computed in one place from the hashes of its inputs,
// its options serialised whole (options_json.h) and the code hash of every module it runs
// (code_hash.h) — never a hand-written version number.
//
//   SimulateStage   scene + dataset options            -> ground truth per throw
//   TrackStage      simulate + emulation + tracker     -> tracker output (+ its ground truth)
//   SampleAndWindow tracks + sampler + dataset options -> RunWindows (in memory, the one place
//                                                         tracks are sampled and windowed)
//   TrainStage / BaselineStage / RecordedStage / RecordedSweepStage: RunWindows -> figures
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "evtraj/core/learn/seq2seq_model.h"
#include "evtraj/core/learn/trainer.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track.h"
#include "evtraj/study/cache.h"
#include "evtraj/study/config.h"
#include "evtraj/study/study.h"

namespace evtraj::study {

struct StageContext {
  const BenchConfig* config = nullptr;
  StageCache* cache = nullptr;
  std::string program_version;
  bool quiet = false;
  // 0: the track stage emulates every throw itself; N: it collects N data shards (RunDataShard).
  int shards = 0;
};

struct StageOutput {
  StageKey key;
  std::filesystem::path dir;
  nlohmann::json summary;
  bool reused = false;
  // Wall time of this call, and what computing the stage took (the same when it ran now; from
  // its summary when reused, -1 if unknown).
  double seconds = 0;
  double compute_seconds = 0;
};

// The modules whose code a stage runs (names of code_hash.h).
using CodeModules = std::vector<std::string_view>;
extern const CodeModules kSimulateCode;
// The track stage's modules: the OSMesa renderer's only when the study renders with it.
CodeModules TrackCode(const BenchConfig& config);
extern const CodeModules kLearnCode;

// The key of `stage`: {"inputs": hashes of what it reads, "options": its complete options,
// "code": the hashes of `code`}.
StageKey KeyOf(const std::string& stage, nlohmann::json inputs, nlohmann::json options,
               const CodeModules& code);

// ---- data: simulate, emulate + track ----

// The options of the simulate stage (the scene by content) and of the track stage.
nlohmann::json SimulateOptionsJson(const BenchConfig& config);
nlohmann::json TrackOptionsJson(const BenchConfig& config);
StageKey SimulateKey(const BenchConfig& config);
StageKey TrackKey(const BenchConfig& config, const StageKey& simulate);

// Data shard k of N — the throws i with i % N == k simulated, emulated and tracked into
// <cache>/shards/track-<hash>/<k>-of-<N>/ — for the track stage to collect. Resumes; returns the
// shard's counts (stored in its complete.json).
nlohmann::json RunDataShard(const StageContext& context, int shard, int shards);
bool DataShardComplete(const StageContext& context, int shard, int shards);

// Simulated throws (SIMDIR in <stage dir>/sim).
StageOutput SimulateStage(const StageContext& context);

// Tracker output per throw (<stage dir>/tracks/trajectory_NNNNNN.csv) with the ground truth it
// tracked (<stage dir>/truth/trajectory_NNNNNN.csv: the projected centre while in view, on the
// same clock): the tracker on emulated events, or the projected ground truth itself when
// emulation is off. With context.shards = N it collects the N data shards instead of emulating
// (an error names a missing one).
StageOutput TrackStage(const StageContext& context, const StageOutput& simulated);

// A throw's tracker output and the ground truth it tracked.
struct TrackedThrow {
  Track track;
  Track truth;
};
std::vector<TrackedThrow> LoadTracks(const StageOutput& tracked, int64_t count);
std::vector<Track> TracksOf(const std::vector<TrackedThrow>& tracked);

// Content hash of the recorded trajectories (names and bytes of its real_traj_*.txt).
std::string HashRecordedDir(const std::filesystem::path& dir);

// ---- runs: sampling and windows ----

// The runs of a study: the main one, the window sweeps of Fig. 4 and the strategy sweep of
// Fig. 5a. Fig. 5a compares strategies over the same time spans, so its windows come from each
// sampling's mean rate on the tracks (ResolveSlot); the others are known up front.
struct RunSlot {
  std::string figure;  // "main", "fig4a", "fig4b", "fig5a"
  RunSpec spec;        // w_in / w_out unset (0) when same_time_span
  bool same_time_span = false;
};
RunSpec MainRun(const BenchConfig& config);
std::vector<RunSlot> StudySlots(const BenchConfig& config);
RunSpec ResolveSlot(const BenchConfig& config, const RunSlot& slot,
                    const std::vector<Track>& tracks);

// The sampler of a run (spatial D px, placed as sampling.spatial_mode says, or fixed-rate F ms).
SamplerOptions ToSampler(const BenchConfig& config, const RunSpec& run);
// The dataset (windows, split, flips) of a run on the synthetic tracks, and on the recorded ones
// (windows and flips; their split is k-fold, RecordedFolds).
DatasetOptions SyntheticDataset(const BenchConfig& config, const RunSpec& run);
DatasetOptions RecordedDataset(const BenchConfig& config, const RunSpec& run);
KFoldOptions RecordedFolds(const BenchConfig& config);

// Every track sampled by `sampler` (the only sampling of tracks in the study).
std::vector<Track> SampleTracks(const std::vector<Track>& tracks, const SamplerOptions& sampler);
// `track` cut into pieces of the sizes of `like`'s stretches (which must add up to its size).
std::vector<Track> CutLike(const Track& track, const std::vector<Track>& like);

// A run's samples and windows: the synthetic tracks split by trajectory, and the recorded
// trajectories (all of them, and k-fold by throw: every recorded throw is in one fold's test
// part). Computed once per run, shared by its trainings, baselines, sim-to-real and the report.
struct RunWindows {
  RunSpec run;
  // Per synthetic throw: its samples (stretches joined) and its stretches (sampling.max_gap_ms).
  std::vector<Track> sampled;
  std::vector<std::vector<Track>> sampled_stretches;
  Dataset synthetic;
  std::vector<Track> recorded_sampled;
  std::vector<std::vector<Track>> recorded_stretches;
  WindowSet recorded_all;
  std::vector<Dataset> recorded_folds;
};
RunWindows SampleAndWindow(const BenchConfig& config, const std::vector<Track>& tracks,
                           const std::vector<Track>& recorded, const RunSpec& run);

// The windows of `set` that come from trajectory id `trajectory` (in order).
WindowSet SelectTrajectory(const WindowSet& set, int32_t trajectory);

// What a run's figures depend on: the tracks and recorded set by hash, the sampler and datasets.
nlohmann::json RunInputsJson(const std::string& tracks_hash, const std::string& recorded_hash);
nlohmann::json RunOptionsJson(const BenchConfig& config, const RunSpec& run);

// ---- learning: trainings, baselines, sim-to-real ----

// A stage's training options from training.* (seed `seed`); with `key`, checkpointed outside the
// stage directory (which an interrupted stage empties) so that an interrupted training resumes.
TrainOptions ToTrainOptions(const StageContext& context, const StageKey* key, uint64_t seed);
// The LSTM's shape for `run` (training.hidden and decoder, the run's w_in and w_out).
Seq2SeqShape ModelShape(const TrainingConfig& c, const RunSpec& run);

StageKey TrainKey(const BenchConfig& config, const StageKey& tracked,
                  const std::string& recorded_hash, const RunSpec& run, uint64_t seed);

// One training (with training seed `seed`) + evaluation: the LSTM on the synthetic test split and
// (if any) on all recorded trajectories, with intervals, per-window-type errors and per-throw
// error sums (ScoreJson).
StageOutput TrainStage(const StageContext& context, const StageOutput& tracked,
                       const std::string& recorded_hash, const RunWindows& windows, uint64_t seed);

// Constant velocity and ballistic + bounce on the windows of a run: the synthetic test split and,
// with recorded trajectories, all of them and their held-out split. The ballistic table line
// and gravity are fitted on the matching training windows.
StageOutput BaselineStage(const StageContext& context, const StageOutput& tracked,
                          const std::string& recorded_hash, const RunWindows& windows);

// Sim-to-real on recorded fold `fold`'s test throws: the synthetic model of `synthetic_run`
// against models trained on the fold's recorded training throws: from scratch, on synthetic +
// recorded windows, and fine-tuned from the synthetic model (pretrain -> fine-tune); and the
// baselines fitted on the same training throws.
StageOutput RecordedStage(const StageContext& context, const StageOutput& synthetic_run,
                          const std::string& recorded_hash, const RunWindows& windows, int fold);

// Fig. 5a on real data, fold `fold`: an LSTM trained and tested on the recorded trajectories with
// the sampling of `windows.run`, whose windows span the same times at the recorded rate.
StageOutput RecordedSweepStage(const StageContext& context, const std::string& recorded_hash,
                               const RunWindows& windows, int fold);

// `config` with its dataset and training thread counts set to `threads` (unchanged when 0).
BenchConfig WithThreads(BenchConfig config, int threads);

}  // namespace evtraj::study
