#include "evtraj/study/study.h"

#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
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
#include "evtraj/study/compare_rows.h"
#include "evtraj/study/excess_by_throw.h"
#include "evtraj/study/fidelity_diagnosis.h"
#include "pause_pretrain.h"
#include "report.h"
#include "sim_to_real.h"
#include "stages.h"
#include "tracker_bias_apply.h"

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

// One data set of the study (one of dataset.seeds): its config, stage context, stages and tracks.
// Held by unique_ptr: `context` points into `config`.
struct DataSet {
  BenchConfig config;
  StageContext context;
  StageOutput simulated;
  StageOutput tracked;
  std::vector<TrackedThrow> throws;
  std::vector<Track> tracks;
};

// Data set k's test throws are ids + k * kDataSetIdStride in pooled scores: the throws of two
// data sets are different throws (recorded throws are the same in every data set).
constexpr int32_t kDataSetIdStride = 1 << 24;

json OffsetThrowIds(json score, int k) {
  if (k == 0 || !score.contains("per_throw")) return score;
  for (auto& [metric, sums] : score["per_throw"].items())
    for (auto& id : sums["ids"]) id = id.get<int32_t>() + k * kDataSetIdStride;
  return score;
}

// One run of the sweep: a training per data set and seed (figures mean ± std over them,
// per-seed values kept) and the baselines on the same windows. `windows[k]` are data set k's.
// `first_data_set` gets the first data set's trainings, one per seed (the first one's model draws
// Fig. 3; each seeds its sim-to-real stages).
json RunWithSeeds(const std::vector<std::unique_ptr<DataSet>>& data,
                  const std::string& recorded_hash, const std::vector<RunWindows>& windows,
                  const std::vector<uint64_t>& seeds, Progress* progress, json* timings,
                  std::vector<StageOutput>* first_data_set) {
  const BenchConfig& config = data[0]->config;
  const std::string label = windows[0].run.Label();
  const bool several = data.size() > 1;
  auto suffix = [&](size_t k) {
    return several ? "/data" + std::to_string(data[k]->config.dataset.seed) : std::string();
  };
  std::map<std::string, std::vector<json>> lstm_scores;  // set -> per (data set, seed)
  std::map<std::string, std::map<std::string, std::vector<json>>> baseline_scores;
  json per_seed = json::array();
  json fitted;
  for (size_t k = 0; k < data.size(); ++k) {
    const StageContext& context = data[k]->context;
    for (uint64_t seed : seeds) {
      const StageOutput t = TrainStage(context, data[k]->tracked, recorded_hash, windows[k], seed);
      (*timings)["train/" + label + "/seed" + std::to_string(seed) + suffix(k)] = t.compute_seconds;
      if (k == 0) first_data_set->push_back(t);
      json brief = {{"seed", seed},
                    {"training",
                     {{"best_epoch", t.summary["training"]["best_epoch"]},
                      {"best_val_loss", t.summary["training"]["best_val_loss"]},
                      {"seconds", t.summary["training"]["seconds"]}}}};
      if (several) brief["dataset_seed"] = data[k]->config.dataset.seed;
      for (const char* set : {"test", "recorded"}) {
        if (!t.summary.contains(set) || !t.summary[set].contains("lstm")) continue;
        lstm_scores[set].push_back(set == std::string("test")
                                       ? OffsetThrowIds(t.summary[set]["lstm"], int(k))
                                       : t.summary[set]["lstm"]);
        for (const char* m : {"spatial_rmse_px", "temporal_rmse_ms"})
          brief[set][m] = t.summary[set]["lstm"][m];
      }
      per_seed.push_back(brief);
      progress->Advance();
    }
    if (config.baselines.enabled) {
      const StageOutput b = BaselineStage(context, data[k]->tracked, recorded_hash, windows[k]);
      (*timings)["baselines/" + label + suffix(k)] = b.compute_seconds;
      for (const char* set : {"test", "recorded"}) {
        if (!b.summary.contains(set)) continue;
        for (const auto& [predictor, score] : b.summary[set].items())
          baseline_scores[set][predictor].push_back(
              set == std::string("test") ? OffsetThrowIds(score, int(k)) : score);
      }
      if (k == 0) fitted = b.summary["fitted"];
    }
  }
  json run = first_data_set->front().summary;
  run.erase("seed");
  run["seeds"] = per_seed;
  for (auto& [set, scores] : lstm_scores) run[set]["lstm"] = CombineScores(scores, config);
  // one data set: the baselines' own scores (deterministic: no seed to combine over)
  for (auto& [set, by_predictor] : baseline_scores)
    for (auto& [predictor, scores] : by_predictor)
      run[set][predictor] = several ? CombineScores(scores, config) : scores.front();
  if (config.baselines.enabled) run["baselines_fitted"] = fitted;
  return run;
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

// Table 1, the shape statistics and the fidelity table: what the tracks are, before training.
void DescribeTracks(const BenchConfig& config, const std::vector<Track>& tracks,
                    const std::vector<Track>& recorded, json* results) {
  // Table 1: computational rates of the raw tracker output and of spatial sampling.
  const SpatialMode mode = ParseSpatialModeName(config.sampling.spatial_mode);
  json rates = json::object();
  rates["synthetic"] = RateTableToJson(ComputeRateTable(tracks, config.sampling.spatial_d_px, mode),
                                       "synthetic (" + config.name + ")");
  if (!recorded.empty())
    rates["recorded"] =
        RateTableToJson(ComputeRateTable(recorded, config.sampling.spatial_d_px, mode),
                        "recorded (70 real ATIS trajectories)");
  (*results)["rates"] = rates;

  // How the synthetic throws compare with the recorded ones (what the scene is tuned to).
  json shapes = {{"synthetic", ShapeStatsToJson(tracks)}};
  if (!recorded.empty()) shapes["recorded"] = ShapeStatsToJson(recorded);
  (*results)["sim_vs_recorded"] = shapes;
  if (!recorded.empty()) {
    (*results)["fidelity"] = FidelityTableJson(tracks, recorded, config.windows.sweep_d_px);
    // beside each failing row, which effect the data point at (fidelity_diagnosis.h)
    AddFidelityDiagnosis(tracks, recorded, &(*results)["fidelity"]);
  }
}

// Which recorded throws the synthetic-only model loses on against the recorded-only one, by
// per-throw statistic (excess_by_throw.h): whether a fidelity row's mismatch costs transfer.
void AddExcessByThrow(const BenchConfig& config, const std::vector<Track>& tracks,
                      const std::vector<Track>& recorded, json* gap) {
  const char* a = "trained_on_synthetic";
  const char* b = "trained_on_recorded";
  if (!gap->contains(a) || !gap->contains(b)) return;
  ThrowExcessOptions o;
  o.resamples = config.statistics.resamples;
  o.level = config.statistics.level;
  o.seed = config.statistics.seed;
  o.alpha = config.statistics.alpha;
  (*gap)["excess_by_throw"] = ExcessByThrowJson(
      tracks, recorded, LogRatioPerThrow((*gap)[a], (*gap)[b], recorded.size()), a, b, o);
}

// The runs of the sweep: results.json's "runs" and "figures", the first data set's trainings of
// each run, one per seed (the first one's model draws Fig. 3) and the main run's windows.
struct SweepOutput {
  json runs;
  json figures;
  std::map<std::string, std::vector<StageOutput>> trained;
  RunWindows main_windows;
};
SweepOutput RunSweep(const std::vector<std::unique_ptr<DataSet>>& data,
                     const std::vector<Track>& recorded, const std::string& recorded_hash,
                     json* timings) {
  const BenchConfig& config = data[0]->config;
  const std::vector<Track>& tracks = data[0]->tracks;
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
    trainings += static_cast<int64_t>(config.RunSeeds(only).size() * data.size());
  Progress progress("study runs", trainings, "trainings", data[0]->context.quiet);
  SweepOutput out;
  out.runs = json::object();
  out.figures = {{"fig4a", json::array()}, {"fig4b", json::array()}, {"fig5a", json::array()}};
  for (const auto& [figure, spec] : runs) {
    const std::string label = spec.Label();
    if (figure != "main") out.figures[figure].push_back(label);
    if (out.trained.count(label)) continue;
    // every data set with the windows resolved on the first (Fig. 5a: from its mean rates)
    std::vector<RunWindows> windows;
    for (const auto& d : data)
      windows.push_back(SampleAndWindow(d->config, d->tracks, recorded, spec));
    out.runs[label] = RunWithSeeds(data, recorded_hash, windows, config.RunSeeds(sweep_only[label]),
                                   &progress, timings, &out.trained[label]);
    if (label == main_run.Label()) out.main_windows = std::move(windows[0]);
  }
  progress.Finish();
  return out;
}

// The paper's comparisons on the synthetic test throws: the LSTM against each baseline (main
// run) and D = sweep D against F = 5 ms (Fig. 5a).
json SyntheticComparisons(const BenchConfig& config, const std::vector<Track>& tracks,
                          const json& runs) {
  json comparisons = json::array();
  const json& main_test = runs[MainRun(config).Label()]["test"];
  for (const char* baseline : {"ballistic", "constant_velocity"}) {
    if (main_test.contains(baseline))
      comparisons.push_back(Compare("synthetic: LSTM vs " + std::string(baseline) + " (main run)",
                                    "lstm", main_test["lstm"], baseline, main_test[baseline],
                                    config));
  }
  CompareSpatialFixed("synthetic Fig. 5a",
                      Fig5aLabel(config, "spatial", config.windows.sweep_d_px, tracks),
                      Fig5aLabel(config, "fixed", 5, tracks), runs, config, &comparisons);
  return comparisons;
}

// How much the cuts at tracking losses take from the main run (results.json "tracking_losses"):
// throws cut and windows left, against the same tracks sampled and windowed whole.
json TrackingLossesJson(const BenchConfig& config, const std::vector<Track>& tracks,
                        const std::vector<Track>& recorded, const RunWindows& main) {
  const SamplerOptions sampler = ToSampler(config, main.run);
  WindowOptions windows;
  windows.w_in = main.run.w_in;
  windows.w_out = main.run.w_out;
  auto side = [&](const std::vector<Track>& whole, const std::vector<std::vector<Track>>& cut) {
    int64_t throws_cut = 0, stretches = 0;
    std::vector<Track> flat;
    for (const auto& s : cut) {
      throws_cut += s.size() > 1 ? 1 : 0;
      stretches += static_cast<int64_t>(s.size());
      flat.insert(flat.end(), s.begin(), s.end());
    }
    return json{{"throws", whole.size()},
                {"throws_cut", throws_cut},
                {"stretches", stretches},
                {"windows", MakeWindows(flat, windows).size()},
                {"windows_uncut", MakeWindows(SampleTracks(whole, sampler), windows).size()}};
  };
  json out = {{"max_gap_ms", config.sampling.max_gap_ms},
              {"synthetic", side(tracks, main.sampled_stretches)}};
  if (!recorded.empty()) out["recorded"] = side(recorded, main.recorded_stretches);
  return out;
}

// Every k-fold sim-to-real comparison again on the throws the scene was not calibrated on.
void AddHoldoutComparisons(const BenchConfig& config, const std::vector<std::string>& names,
                           const json& gap, json* comparisons) {
  const std::vector<int32_t> holdout = ListedThrows(config.recorded.holdout, names);
  const std::string prefix = "recorded (k-fold): ";
  const size_t count = comparisons->size();
  for (size_t i = 0; i < count; ++i) {
    const json c = (*comparisons)[i];  // a copy: push_back below may reallocate
    const std::string name = c["name"].get<std::string>();
    const std::string a = c["a"].get<std::string>(), b = c["b"].get<std::string>();
    if (name.rfind(prefix, 0) != 0 || !gap.contains(a) || !gap.contains(b)) continue;
    comparisons->push_back(Compare("recorded, " + std::to_string(holdout.size()) +
                                       " throws not calibrated on (k-fold): " + a + " vs " + b,
                                   a, gap[a], b, gap[b], config, &holdout));
  }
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

  json results = {{"config", config_in.ToJson()},
                  {"program",
                   {{"version", ProgramVersion()},
                    {"commit", ProgramCommit()},
                    {"toolchain", Toolchain()},
                    {"code", AllCodeHashes()}}},
                  {"program_version", options.program_version},
                  {"machine", MachineJson()},
                  {"cache_dir", options.cache_dir.string()}};
  json timings = json::object();

  // 1-2. per data set: simulate, then emulate + track (or the projected ground truth).
  std::vector<std::unique_ptr<DataSet>> data;
  json datasets = json::array();
  for (uint64_t seed : config.dataset.AllSeeds()) {
    auto d = std::make_unique<DataSet>();
    d->config = config.ForDatasetSeed(seed);
    d->context = context;
    d->context.config = &d->config;
    const std::string suffix = data.empty() ? "" : "/data" + std::to_string(seed);
    d->simulated = SimulateStage(d->context);
    timings["simulate" + suffix] = d->simulated.compute_seconds;
    d->tracked = TrackStage(d->context, d->simulated);
    timings["track" + suffix] = d->tracked.compute_seconds;
    d->throws = LoadStudyTracks(d->config, &d->tracked);
    d->tracks = TracksOf(d->throws);
    datasets.push_back(
        {{"seed", seed}, {"simulate", d->simulated.summary}, {"track", d->tracked.summary}});
    data.push_back(std::move(d));
  }
  results["simulate"] = data[0]->simulated.summary;
  results["track"] = data[0]->tracked.summary;
  if (data.size() > 1) results["datasets"] = datasets;
  const StageContext& first_context = data[0]->context;
  const StageOutput& tracked = data[0]->tracked;
  const std::vector<TrackedThrow>& tracked_throws = data[0]->throws;
  const std::vector<Track>& tracks = data[0]->tracks;

  std::vector<Track> recorded;
  std::vector<std::string> recorded_names;
  std::string recorded_hash = "none";
  if (config.recorded.enabled) {
    recorded = ReadRecordedTrajectories(config.recorded.path, &recorded_names);
    recorded_hash = HashRecordedDir(config.recorded.path);
  }

  DescribeTracks(config, tracks, recorded, &results);

  // The runs: the main one, the window sweeps of Fig. 4 and the strategy sweep of Fig. 5a.
  const RunSpec main_run = MainRun(config);
  SweepOutput sweep = RunSweep(data, recorded, recorded_hash, &timings);
  const json& run_results = sweep.runs;
  const std::vector<StageOutput>& main_trained = sweep.trained.at(main_run.Label());
  const StageOutput& main_first = main_trained.front();
  const RunWindows& main_windows = sweep.main_windows;
  results["runs"] = sweep.runs;
  results["main_run"] = main_run.Label();
  results["figures"] = sweep.figures;
  if (config.sampling.max_gap_ms > 0)
    results["tracking_losses"] = TrackingLossesJson(config, tracks, recorded, main_windows);

  // The paper's comparisons as paired tests over the same test throws.
  json comparisons = SyntheticComparisons(config, tracks, run_results);
  // synthetic models whose tracks pause as the recorded tracker's do, on every recorded throw
  const std::vector<StageOutput> paused =
      PausePretrained(first_context, tracked, recorded_hash, main_windows, &timings);
  if (const json on_recorded = PausedOnRecorded(paused, config); !on_recorded.is_null())
    results["runs"][main_run.Label()]["recorded"]["lstm_tracker_pauses"] = on_recorded;
  if (!recorded.empty() && config.recorded.cross_validation) {
    results["sim_to_real"] =
        SimToReal(first_context, main_trained, recorded_hash, main_windows, &timings, &comparisons);
    AddPauseRows(first_context, paused, main_first, recorded_hash, main_windows,
                 &results["sim_to_real"], &timings, &comparisons);
    AddExcessByThrow(config, tracks, recorded, &results["sim_to_real"]);
    if (!config.recorded.holdout.empty())
      AddHoldoutComparisons(config, recorded_names, results["sim_to_real"], &comparisons);
    results["recorded_fig5a"] = RecordedSweep(first_context, recorded, recorded_hash, &timings);
    CompareSpatialFixed("recorded Fig. 5a (k-fold)",
                        Fig5aLabel(config, "spatial", config.windows.sweep_d_px, recorded),
                        Fig5aLabel(config, "fixed", 5, recorded), results["recorded_fig5a"], config,
                        &comparisons);
  }
  results["comparisons"] = comparisons;
  if (config.endpoint.enabled)
    results["endpoint"] = EndPointStudy(first_context, tracked, tracked_throws, recorded_hash,
                                        main_windows, main_first, &timings);

  double compute = 0;
  for (const auto& [stage, seconds] : timings.items())
    compute += std::max(0.0, seconds.get<double>());
  timings["all_stages_computed"] = compute;
  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count();
  results["timings_s"] = timings;

  WriteReport(config, ParseStudyResults(results),
              MakeReportInputs(config, tracks, recorded, main_windows, main_first.dir),
              results_dir);
  WriteFileAtomic(results_dir / "results.json", results.dump(2) + "\n");
  return results;
}

}  // namespace evtraj::study
