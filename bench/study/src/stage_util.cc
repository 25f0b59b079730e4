#include "stage_util.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "evtraj/study/code_hash.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

const CodeModules kSimulateCode = {"core_util", "scene", "sim", "stage_data"};
const CodeModules kLearnCode = {"core_util",  "core_events",   "core_track",
                                "core_learn", "stage_windows", "stage_learn"};

CodeModules TrackCode(const BenchConfig& config) {
  CodeModules code = {"core_util", "core_events", "core_track", "scene", "emulator", "stage_data"};
  if (config.emulation.enabled &&
      config.emulation.options.renderer == emulator::RendererKind::kOsmesa)
    code.push_back("emulator_osmesa");
  return code;
}

StageKey KeyOf(const std::string& stage, json inputs, json options, const CodeModules& code) {
  return MakeStageKey(
      stage,
      {{"inputs", std::move(inputs)}, {"options", std::move(options)}, {"code", CodeHashes(code)}});
}

namespace {

// What computing a stage took, as its summary recorded it; -1 when unknown.
double ComputeSeconds(const json& summary) {
  return summary.contains("stage_seconds") ? summary["stage_seconds"].get<double>() : -1;
}

}  // namespace

StageOutput RunCached(const StageContext& context, StageKey key,
                      const std::function<json(const fs::path&)>& run) {
  StageOutput out;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  out.summary = context.cache->Run(
      key,
      [&](const fs::path& dir) {
        json summary = run(dir);
        summary["stage_seconds"] = elapsed();
        return summary;
      },
      &out.reused);
  out.seconds = elapsed();
  out.compute_seconds = out.reused ? ComputeSeconds(out.summary) : out.seconds;
  out.dir = context.cache->Dir(key);
  out.key = std::move(key);
  if (!context.quiet) {
    std::fprintf(stderr, "stage %s %s: %s in %.1f s\n", out.key.stage.c_str(), out.key.hash.c_str(),
                 out.reused ? "reused" : "done", out.seconds);
  }
  return out;
}

std::string TrajectoryName(int64_t i, const char* extension) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "trajectory_%06lld%s", static_cast<long long>(i), extension);
  return buf;
}

json ErrorsToJson(const PredictionErrors& e) {
  return {{"spatial_rmse_px", e.spatial_rmse_px},
          {"temporal_rmse_ms", e.temporal_rmse_ms},
          {"final_spatial_rmse_px", e.final_spatial_rmse_px},
          {"final_temporal_rmse_ms", e.final_temporal_rmse_ms},
          {"windows", e.windows}};
}

json RatesToJson(const RateStats& r) {
  return {{"mean_hz", r.mean_hz},
          {"std_hz", r.std_hz},
          {"median_instant_hz", r.median_instant_hz},
          {"trajectories", r.trajectories},
          {"samples", r.samples}};
}

json TrainingToJson(const TrainSummary& s) {
  return {{"ok", s.ok},
          {"message", s.message},
          {"epochs_done", s.epochs_done},
          {"best_epoch", s.best_epoch},
          {"best_val_loss", s.best_val_loss},
          {"train_loss", s.train_loss},
          {"val_loss", s.val_loss},
          {"seconds", s.seconds},
          {"windows_per_second", s.windows_per_second}};
}

BenchConfig WithThreads(BenchConfig config, int threads) {
  if (threads > 0) {
    config.dataset.threads = threads;
    config.training.threads = threads;
  }
  return config;
}

}  // namespace evtraj::study
