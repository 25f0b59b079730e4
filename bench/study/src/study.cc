#include "evtraj/study/study.h"

#include <sys/utsname.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "aggregate.h"
#include "endpoint_stages.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/learn/predictor.h"
#include "evtraj/core/track/fidelity_table.h"
#include "evtraj/core/track/rates.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track_fidelity.h"
#include "evtraj/core/track/track_shape.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/core/util/ks_test.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/quantile.h"
#include "evtraj/study/code_hash.h"
#include "report.h"
#include "stages.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The report inputs: the plots' data of the main run (windows `main`, model in main_run_dir).
ReportInputs MakeReportInputs(const BenchConfig& config, const std::vector<Track>& tracks,
                              const std::vector<Track>& recorded, const RunWindows& main,
                              const fs::path& main_run_dir) {
  ReportInputs in;
  in.tracks = tracks;
  in.recorded = recorded;
  const std::vector<int32_t>& test = main.synthetic.split.test;
  if (test.empty() || test[0] >= static_cast<int32_t>(tracks.size())) return in;
  const int32_t first = test[0];
  in.rate_track = tracks[first];
  for (double d : config.sampling.spatial_d_px) {
    SamplerOptions o;
    o.strategy = SamplingStrategy::kSpatial;
    o.distance_px = d;
    o.spatial_mode = ParseSpatialModeName(config.sampling.spatial_mode);
    in.rate_sampled.push_back({d, SampleTracks({tracks[first]}, o)[0]});
  }
  // the unflipped copy's windows of the main test split (WindowSet::trajectory = 2 throw + flip)
  in.query_track = main.sampled[first];
  in.query_windows = SelectTrajectory(main.synthetic.test, 2 * first);
  if (in.query_windows.size() > 0)
    in.query_predictions = PredictWindows(LoadModel(main_run_dir / "model"), in.query_windows);
  return in;
}

// The machine a study ran on: CPU model, logical cores, OS.
json MachineJson() {
  std::string cpu = "unknown";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  utsname u{};
  const bool ok = uname(&u) == 0;
  return {{"cpu", cpu},
          {"logical_cores", std::thread::hardware_concurrency()},
          {"os", ok ? std::string(u.sysname) + " " + u.release + " " + u.machine : "unknown"}};
}

// The label of Fig. 5a's run with `strategy` and `parameter` at the rates of `on` ("" if none).
std::string Fig5aLabel(const BenchConfig& config, const std::string& strategy, double parameter,
                       const std::vector<Track>& on) {
  for (const RunSlot& slot : StudySlots(config))
    if (slot.figure == "fig5a" && slot.spec.strategy == strategy &&
        slot.spec.parameter == parameter)
      return ResolveSlot(config, slot, on).Label();
  return "";
}

// One run of the sweep: a training per seed (figures mean ± std over seeds, per-seed values kept)
// and the baselines on the same windows. `first` gets the first seed's training (its model draws
// Fig. 3 and seeds the sim-to-real stage).
json RunWithSeeds(const StageContext& context, const StageOutput& tracked,
                  const std::string& recorded_hash, const RunWindows& windows,
                  const std::vector<uint64_t>& seeds, Progress* progress, json* timings,
                  StageOutput* first) {
  const BenchConfig& config = *context.config;
  const std::string label = windows.run.Label();
  std::map<std::string, std::vector<json>> lstm_scores;  // set -> per seed
  json per_seed = json::array();
  for (uint64_t seed : seeds) {
    const StageOutput t = TrainStage(context, tracked, recorded_hash, windows, seed);
    (*timings)["train/" + label + "/seed" + std::to_string(seed)] = t.compute_seconds;
    if (per_seed.empty()) *first = t;
    json brief = {{"seed", seed},
                  {"training",
                   {{"best_epoch", t.summary["training"]["best_epoch"]},
                    {"best_val_loss", t.summary["training"]["best_val_loss"]},
                    {"seconds", t.summary["training"]["seconds"]}}}};
    for (const char* set : {"test", "recorded"}) {
      if (!t.summary.contains(set) || !t.summary[set].contains("lstm")) continue;
      lstm_scores[set].push_back(t.summary[set]["lstm"]);
      for (const char* m : {"spatial_rmse_px", "temporal_rmse_ms"})
        brief[set][m] = t.summary[set]["lstm"][m];
    }
    per_seed.push_back(brief);
    progress->Advance();
  }
  json run = first->summary;
  run.erase("seed");
  run["seeds"] = per_seed;
  for (auto& [set, scores] : lstm_scores) run[set]["lstm"] = CombineScores(scores, config);
  if (config.baselines.enabled) {
    const StageOutput b = BaselineStage(context, tracked, recorded_hash, windows);
    (*timings)["baselines/" + label] = b.compute_seconds;
    for (const char* set : {"test", "recorded"}) {
      if (!b.summary.contains(set)) continue;
      for (const auto& [predictor, score] : b.summary[set].items()) run[set][predictor] = score;
    }
    run["baselines_fitted"] = b.summary["fitted"];
  }
  return run;
}

// Sim-to-real on the recorded trajectories, k-fold by throw: every model's score pooled over
// the folds, and its comparisons appended to `comparisons`.
json SimToReal(const StageContext& context, const StageOutput& synthetic_run,
               const std::string& recorded_hash, const RunWindows& main, json* timings,
               json* comparisons) {
  const BenchConfig& config = *context.config;
  std::map<std::string, std::vector<json>> by_model;  // model -> per fold
  json per_fold = json::array();
  for (int k = 0; k < static_cast<int>(main.recorded_folds.size()); ++k) {
    const StageOutput gap = RecordedStage(context, synthetic_run, recorded_hash, main, k);
    (*timings)["recorded/fold" + std::to_string(k)] = gap.compute_seconds;
    json brief = {{"fold", k}, {"test_throws", gap.summary["split"]["test"]}};
    if (gap.summary.contains("finetune_learning_rate"))
      brief["finetune_learning_rate"] = gap.summary["finetune_learning_rate"];
    for (const char* model :
         {"trained_on_recorded", "trained_on_synthetic", "trained_on_synthetic_plus_recorded",
          "pretrained_synthetic_finetuned_recorded"}) {
      for (const auto& [predictor, score] : gap.summary[model].items()) {
        const std::string name = predictor == "lstm" ? std::string(model) : predictor;
        by_model[name].push_back(score);
        brief[name] = score["spatial_rmse_px"];
      }
    }
    per_fold.push_back(brief);
  }
  json gap = {{"label", main.run.Label()}, {"folds", per_fold}};
  for (auto& [model, scores] : by_model) gap[model] = CombineScores(scores, config);
  const std::pair<const char*, const char*> claims[] = {
      {"trained_on_recorded", "trained_on_synthetic"},
      {"trained_on_synthetic", "ballistic"},
      {"pretrained_synthetic_finetuned_recorded", "trained_on_recorded"},
      {"trained_on_recorded", "ballistic"}};
  for (const auto& [a, b] : claims) {
    if (gap.contains(a) && gap.contains(b))
      comparisons->push_back(Compare("recorded (k-fold): " + std::string(a) + " vs " + b, a, gap[a],
                                     b, gap[b], config));
  }
  return gap;
}

// Fig. 5a trained and tested on the recorded trajectories (k-fold), each run's scores pooled
// over the folds.
json RecordedSweep(const StageContext& context, const std::vector<Track>& recorded,
                   const std::string& recorded_hash, json* timings) {
  const BenchConfig& config = *context.config;
  json sweep = json::object();
  for (const RunSlot& slot : StudySlots(config)) {
    if (slot.figure != "fig5a") continue;
    const RunSpec spec = ResolveSlot(config, slot, recorded);
    const RunWindows w = SampleAndWindow(config, {}, recorded, spec);
    std::map<std::string, std::vector<json>> scores;
    json r;
    for (int k = 0; k < static_cast<int>(w.recorded_folds.size()); ++k) {
      const StageOutput f = RecordedSweepStage(context, recorded_hash, w, k);
      (*timings)["recorded_sweep/" + spec.Label() + "/fold" + std::to_string(k)] =
          f.compute_seconds;
      if (r.is_null()) r = f.summary;
      if (f.summary.contains("skipped")) continue;
      for (const auto& [predictor, score] : f.summary["test"].items())
        scores[predictor].push_back(score);
    }
    r.erase("fold");
    r.erase("training");
    r["test"] = json::object();
    for (auto& [predictor, s] : scores) r["test"][predictor] = CombineScores(s, config);
    sweep[spec.Label()] = r;
  }
  return sweep;
}

// "D = sweep D beats F = 5 ms" on one set of Fig. 5a runs, when both are in it.
void CompareSpatialFixed(const std::string& name, const std::string& spatial,
                         const std::string& fixed, const json& runs, const BenchConfig& config,
                         json* comparisons) {
  if (spatial.empty() || fixed.empty() || !runs.contains(spatial) || !runs.contains(fixed)) return;
  const json& a = runs[spatial]["test"];
  const json& b = runs[fixed]["test"];
  if (!a.contains("lstm") || !b.contains("lstm")) return;
  comparisons->push_back(Compare(name + ": " + spatial + " vs " + fixed, spatial, a["lstm"], fixed,
                                 b["lstm"], config));
}

}  // namespace

json RunStudy(const BenchConfig& config_in, const StudyOptions& options) {
  const auto study_start = std::chrono::steady_clock::now();
  const BenchConfig config = WithThreads(config_in, options.threads);
  StageCache cache(options.cache_dir);
  StageContext context{&config, &cache, options.program_version, options.quiet, options.shards};
  const fs::path results_dir =
      options.results_dir.empty() ? fs::path("results") / config.name : options.results_dir;
  fs::create_directories(results_dir);

  json results = {
      {"config", config_in.ToJson()},
      {"program",
       {{"version", ProgramVersion()}, {"commit", ProgramCommit()}, {"code", AllCodeHashes()}}},
      {"program_version", options.program_version},
      {"machine", MachineJson()},
      {"cache_dir", options.cache_dir.string()}};
  json timings = json::object();

  // 1-2. simulate, then emulate + track (or the projected ground truth).
  const StageOutput simulated = SimulateStage(context);
  timings["simulate"] = simulated.compute_seconds;
  results["simulate"] = simulated.summary;
  const StageOutput tracked = TrackStage(context, simulated);
  timings["track"] = tracked.compute_seconds;
  results["track"] = tracked.summary;
  const std::vector<TrackedThrow> tracked_throws = LoadTracks(tracked, config.dataset.throws);
  const std::vector<Track> tracks = TracksOf(tracked_throws);

  std::vector<Track> recorded;
  std::string recorded_hash = "none";
  if (config.recorded.enabled) {
    recorded = ReadRecordedTrajectories(config.recorded.path);
    recorded_hash = HashRecordedDir(config.recorded.path);
  }

  // Table 1: computational rates of the raw tracker output and of spatial sampling.
  const SpatialMode mode = ParseSpatialModeName(config.sampling.spatial_mode);
  json rates = json::object();
  rates["synthetic"] = RateTableToJson(ComputeRateTable(tracks, config.sampling.spatial_d_px, mode),
                                       "synthetic (" + config.name + ")");
  if (!recorded.empty())
    rates["recorded"] =
        RateTableToJson(ComputeRateTable(recorded, config.sampling.spatial_d_px, mode),
                        "recorded (70 real ATIS trajectories)");
  results["rates"] = rates;

  // How the synthetic throws compare with the recorded ones (what the scene is tuned to).
  json shapes = {{"synthetic", ShapeStatsToJson(tracks)}};
  if (!recorded.empty()) shapes["recorded"] = ShapeStatsToJson(recorded);
  results["sim_vs_recorded"] = shapes;
  if (!recorded.empty())
    results["fidelity"] = FidelityTableJson(tracks, recorded, config.windows.sweep_d_px);

  // The runs: the main one, the window sweeps of Fig. 4 and the strategy sweep of Fig. 5a.
  const RunSpec main_run = MainRun(config);
  std::vector<std::pair<std::string, RunSpec>> runs;  // (figure, spec)
  for (const RunSlot& slot : StudySlots(config))
    runs.push_back({slot.figure, ResolveSlot(config, slot, tracks)});

  // A run trains with every seed unless only Fig. 4's window sweeps use it (windows.sweep_seeds).
  std::map<std::string, bool> sweep_only;  // label -> used by Fig. 4 only
  for (const auto& [figure, spec] : runs) {
    const bool fig4 = figure == "fig4a" || figure == "fig4b";
    auto [it, inserted] = sweep_only.emplace(spec.Label(), fig4);
    if (!inserted) it->second = it->second && fig4;
  }
  int64_t trainings = 0;
  for (const auto& [label, only] : sweep_only)
    trainings += static_cast<int64_t>(config.RunSeeds(only).size());
  Progress progress("study runs", trainings, "trainings", options.quiet);
  std::map<std::string, StageOutput> done;  // the first seed's training of each run
  RunWindows main_windows;
  json run_results = json::object();
  json figures = {{"fig4a", json::array()}, {"fig4b", json::array()}, {"fig5a", json::array()}};
  for (const auto& [figure, spec] : runs) {
    const std::string label = spec.Label();
    if (figure != "main") figures[figure].push_back(label);
    if (done.count(label)) continue;
    RunWindows windows = SampleAndWindow(config, tracks, recorded, spec);
    run_results[label] =
        RunWithSeeds(context, tracked, recorded_hash, windows, config.RunSeeds(sweep_only[label]),
                     &progress, &timings, &done[label]);
    if (label == main_run.Label()) main_windows = std::move(windows);
  }
  progress.Finish();
  results["runs"] = run_results;
  results["main_run"] = main_run.Label();
  results["figures"] = figures;

  // The paper's comparisons as paired tests over the same test throws.
  json comparisons = json::array();
  const json& main_test = run_results[main_run.Label()]["test"];
  for (const char* baseline : {"ballistic", "constant_velocity"}) {
    if (main_test.contains(baseline))
      comparisons.push_back(Compare("synthetic: LSTM vs " + std::string(baseline) + " (main run)",
                                    "lstm", main_test["lstm"], baseline, main_test[baseline],
                                    config));
  }
  CompareSpatialFixed("synthetic Fig. 5a",
                      Fig5aLabel(config, "spatial", config.windows.sweep_d_px, tracks),
                      Fig5aLabel(config, "fixed", 5, tracks), run_results, config, &comparisons);
  if (!recorded.empty() && config.recorded.cross_validation) {
    results["sim_to_real"] = SimToReal(context, done.at(main_run.Label()), recorded_hash,
                                       main_windows, &timings, &comparisons);
    results["recorded_fig5a"] = RecordedSweep(context, recorded, recorded_hash, &timings);
    CompareSpatialFixed("recorded Fig. 5a (k-fold)",
                        Fig5aLabel(config, "spatial", config.windows.sweep_d_px, recorded),
                        Fig5aLabel(config, "fixed", 5, recorded), results["recorded_fig5a"], config,
                        &comparisons);
  }
  results["comparisons"] = comparisons;
  if (config.endpoint.enabled)
    results["endpoint"] = EndPointStudy(context, tracked, tracked_throws, recorded_hash,
                                        main_windows, done.at(main_run.Label()), &timings);

  double compute = 0;
  for (const auto& [stage, seconds] : timings.items())
    compute += std::max(0.0, seconds.get<double>());
  timings["all_stages_computed"] = compute;
  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count();
  results["timings_s"] = timings;

  WriteReport(
      config, results,
      MakeReportInputs(config, tracks, recorded, main_windows, done.at(main_run.Label()).dir),
      results_dir);
  WriteFileAtomic(results_dir / "results.json", results.dump(2) + "\n");
  return results;
}

}  // namespace evtraj::study
