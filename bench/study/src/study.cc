#include "evtraj/study/study.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "evtraj/core/atomic_file.h"
#include "evtraj/core/error.h"
#include "evtraj/core/hash.h"
#include "evtraj/core/progress.h"
#include "evtraj/core/rates.h"
#include "evtraj/core/recorded.h"
#include "evtraj/core/sampler.h"
#include "evtraj/core/track_shape.h"
#include "report.h"
#include "stages.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// Hash of the recorded trajectories' bytes (names and contents), so a changed set retrains.
std::string HashRecordedDir(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".txt") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  uint64_t h = Fnv1a64("recorded");
  for (const auto& f : files) {
    h = Fnv1a64(f.filename().string(), h);
    h = Fnv1a64(ReadFile(f), h);
  }
  return HexDigest(h);
}

double MeanRateHz(const std::vector<Track>& tracks, const RunSpec& spec) {
  const SamplerOptions s = ToSampler(spec);
  std::vector<Track> sampled;
  for (const auto& t : tracks) sampled.push_back(SampleTrack(t, s));
  return ComputeRateStats(sampled).mean_hz;
}

// The paper's Fig. 5a compares strategies over the same time spans: w = duration x mean rate.
RunSpec SameTimeSpan(const BenchConfig& c, const std::vector<Track>& tracks, std::string strategy,
                     double parameter) {
  RunSpec spec{std::move(strategy), parameter, 0, 0};
  const double rate_hz = MeanRateHz(tracks, spec);
  spec.w_in = std::max(2, static_cast<int>(std::lround(c.sampling.input_window_ms * rate_hz / 1e3)));
  spec.w_out = std::max(1, static_cast<int>(std::lround(c.sampling.output_window_ms * rate_hz / 1e3)));
  return spec;
}

}  // namespace

json RunStudy(const BenchConfig& config, const StudyOptions& options) {
  const auto study_start = std::chrono::steady_clock::now();
  StageCache cache(options.cache_dir);
  StageContext context{&config, &cache, options.program_version, options.quiet};
  const fs::path results_dir =
      options.results_dir.empty() ? fs::path("results") / config.name : options.results_dir;
  fs::create_directories(results_dir);

  json results = {{"config", config.ToJson()},
                  {"program_version", options.program_version},
                  {"cache_dir", options.cache_dir.string()}};
  json timings = json::object();

  // 1-2. simulate, then emulate + track (or the projected ground truth).
  const StageOutput simulated = SimulateStage(context);
  timings["simulate"] = simulated.seconds;
  results["simulate"] = simulated.summary;
  const StageOutput tracked = TrackStage(context, simulated);
  timings["track"] = tracked.seconds;
  results["track"] = tracked.summary;
  const std::vector<Track> tracks = LoadTracks(tracked, config.dataset.throws);

  std::vector<Track> recorded;
  std::string recorded_hash = "none";
  if (config.recorded.enabled) {
    recorded = ReadRecordedTrajectories(config.recorded.path);
    recorded_hash = HashRecordedDir(config.recorded.path);
  }

  // Table 1: computational rates of the raw tracker output and of spatial sampling.
  json rates = json::object();
  rates["synthetic"] = RateTableToJson(ComputeRateTable(tracks, config.sampling.spatial_d_px),
                                       "synthetic (" + config.name + ")");
  if (!recorded.empty())
    rates["recorded"] = RateTableToJson(ComputeRateTable(recorded, config.sampling.spatial_d_px),
                                        "recorded (70 real ATIS trajectories)");
  results["rates"] = rates;

  // How the synthetic throws compare with the recorded ones (what the scene is tuned to).
  json shapes = {{"synthetic", ShapeStatsToJson(tracks)}};
  if (!recorded.empty()) shapes["recorded"] = ShapeStatsToJson(recorded);
  results["sim_vs_recorded"] = shapes;

  // The runs: the main one, the window sweeps of Fig. 4 and the strategy sweep of Fig. 5a.
  const RunSpec main_run{"spatial", config.windows.sweep_d_px, config.windows.w_in,
                         config.windows.w_out};
  std::vector<std::pair<std::string, RunSpec>> runs;  // (figure, spec)
  runs.push_back({"main", main_run});
  for (int w_out : config.windows.w_out_sweep)
    runs.push_back({"fig4a", {"spatial", config.windows.sweep_d_px, config.windows.w_in, w_out}});
  for (int w_in : config.windows.w_in_sweep)
    runs.push_back({"fig4b", {"spatial", config.windows.sweep_d_px, w_in, config.windows.w_out}});
  for (double d : config.sampling.spatial_d_px)
    runs.push_back({"fig5a", SameTimeSpan(config, tracks, "spatial", d)});
  for (double f : config.sampling.fixed_f_ms)
    runs.push_back({"fig5a", SameTimeSpan(config, tracks, "fixed", f)});

  std::set<std::string> labels;
  for (const auto& [figure, spec] : runs) labels.insert(spec.Label());
  Progress progress("study runs", static_cast<int64_t>(labels.size()), "runs", options.quiet);
  std::map<std::string, StageOutput> done;
  json run_results = json::object();
  json figures = {{"fig4a", json::array()}, {"fig4b", json::array()}, {"fig5a", json::array()}};
  for (const auto& [figure, spec] : runs) {
    const std::string label = spec.Label();
    if (!done.count(label)) {
      done[label] = TrainStage(context, tracked, tracks, recorded, recorded_hash, spec);
      timings["train/" + label] = done[label].seconds;
      run_results[label] = done[label].summary;
      progress.Advance();
    }
    if (figure != "main") figures[figure].push_back(label);
  }
  progress.Finish();
  results["runs"] = run_results;
  results["main_run"] = main_run.Label();
  results["figures"] = figures;

  // Sim-to-real on the recorded trajectories.
  if (!recorded.empty()) {
    const StageOutput gap = RecordedStage(context, done.at(main_run.Label()), tracks, recorded,
                                          recorded_hash, main_run);
    timings["recorded"] = gap.seconds;
    results["sim_to_real"] = gap.summary;
  }

  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count();
  results["timings_s"] = timings;

  WriteReport(config, results, tracks, recorded, done.at(main_run.Label()).dir, results_dir);
  WriteFileAtomic(results_dir / "results.json", results.dump(2) + "\n");
  return results;
}

}  // namespace evtraj::study
