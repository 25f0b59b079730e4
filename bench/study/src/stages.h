// The stages of a study, each a pure function of its inputs run under the stage cache.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evtraj/core/sampler.h"
#include "evtraj/core/track.h"
#include "evtraj/study/cache.h"
#include "evtraj/study/config.h"
#include "evtraj/study/study.h"

namespace evtraj::study {

struct StageContext {
  const BenchConfig* config = nullptr;
  StageCache* cache = nullptr;
  std::string program_version;
  bool quiet = false;
};

struct StageOutput {
  StageKey key;
  std::filesystem::path dir;
  nlohmann::json summary;
  bool reused = false;
  double seconds = 0;
};

// Simulated throws (SIMDIR in <stage dir>/sim).
StageOutput SimulateStage(const StageContext& context);

// Tracker output per throw (<stage dir>/tracks/trajectory_NNNNNN.csv): the ROI tracker on emulated
// events, or the projected ground truth when emulation is off.
StageOutput TrackStage(const StageContext& context, const StageOutput& simulated);
std::vector<Track> LoadTracks(const StageOutput& tracked, int64_t count);

// One training + evaluation run: sample, window, split, train, evaluate the LSTM and the
// baselines on the synthetic test split and (if given) on the recorded trajectories.
StageOutput TrainStage(const StageContext& context, const StageOutput& tracked,
                       const std::vector<Track>& tracks, const std::vector<Track>& recorded,
                       const std::string& recorded_hash, const RunSpec& run);

// Sim-to-real: on the same held-out recorded trajectories, the synthetic model of
// `synthetic_run` against one trained on the recorded training split and one trained on both
// (the synthetic run's training windows + the recorded ones).
StageOutput RecordedStage(const StageContext& context, const StageOutput& synthetic_run,
                          const std::vector<Track>& tracks, const std::vector<Track>& recorded,
                          const std::string& recorded_hash, const RunSpec& run);

// The sampler of a run (spatial D px or fixed-rate F ms).
SamplerOptions ToSampler(const RunSpec& run);

}  // namespace evtraj::study
