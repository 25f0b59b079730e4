// Runs, their samplers and their windows: the one place the study samples and windows tracks.

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "evtraj/core/track/rates.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/options_json.h"
#include "stages.h"

namespace evtraj::study {

using json = nlohmann::json;

std::string RunSpec::Label() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s_%s%g_in%d_out%d", strategy.c_str(),
                strategy == "spatial" ? "D" : "F", parameter, w_in, w_out);
  return buf;
}

SamplerOptions ToSampler(const BenchConfig& c, const RunSpec& run) {
  SamplerOptions s;
  s.spatial_mode = ParseSpatialModeName(c.sampling.spatial_mode);
  s.strategy = ParseStrategyName(run.strategy);
  if (s.strategy == SamplingStrategy::kSpatial) s.distance_px = run.parameter;
  if (s.strategy == SamplingStrategy::kFixedRate)
    s.period_us = static_cast<int64_t>(std::llround(run.parameter * 1000.0));
  s.Validate();
  return s;
}

std::vector<Track> SampleTracks(const std::vector<Track>& tracks, const SamplerOptions& sampler) {
  std::vector<Track> out;
  out.reserve(tracks.size());
  for (const Track& t : tracks) out.push_back(SampleTrack(t, sampler));
  return out;
}

std::vector<Track> CutLike(const Track& track, const std::vector<Track>& like) {
  std::vector<Track> out;
  size_t begin = 0;
  for (const Track& s : like) {
    EVTRAJ_CHECK(begin + s.size() <= track.size(), "CutLike: stretches of ", begin + s.size(),
                 "+ points for a track of ", track.size());
    out.emplace_back(track.begin() + static_cast<std::ptrdiff_t>(begin),
                     track.begin() + static_cast<std::ptrdiff_t>(begin + s.size()));
    begin += s.size();
  }
  EVTRAJ_CHECK(begin == track.size(), "CutLike: stretches of ", begin, " points for a track of ",
               track.size());
  return out;
}

int64_t MaxGapUs(const BenchConfig& c) {
  return static_cast<int64_t>(std::llround(c.sampling.max_gap_ms * 1000.0));
}

std::vector<std::vector<Track>> SampleStretches(const std::vector<Track>& tracks,
                                                const SamplerOptions& sampler, int64_t max_gap_us) {
  std::vector<std::vector<Track>> out;
  out.reserve(tracks.size());
  for (const Track& t : tracks) {
    std::vector<Track>& stretches = out.emplace_back();
    for (const Track& s : SplitAtGaps(t, max_gap_us)) stretches.push_back(SampleTrack(s, sampler));
  }
  return out;
}

DatasetOptions SyntheticDataset(const BenchConfig& c, const RunSpec& run) {
  DatasetOptions d;
  d.windows.w_in = run.w_in;
  d.windows.w_out = run.w_out;
  d.split.train_fraction = c.split.train_fraction();
  d.split.validation_fraction = c.split.validation_fraction();
  d.split.seed = c.training.seed;
  d.flip_x = c.dataset.flips;
  return d;
}

DatasetOptions RecordedDataset(const BenchConfig& c, const RunSpec& run) {
  DatasetOptions d = SyntheticDataset(c, run);
  d.split = SplitOptions{};  // unused: the recorded split is k-fold
  return d;
}

KFoldOptions RecordedFolds(const BenchConfig& c) {
  KFoldOptions k;
  k.folds = c.recorded.folds;
  k.validation_fraction = c.recorded.validation_fraction;
  k.seed = c.training.seed;
  return k;
}

RunWindows SampleAndWindow(const BenchConfig& c, const std::vector<Track>& tracks,
                           const std::vector<Track>& recorded, const RunSpec& run) {
  RunWindows w;
  w.run = run;
  const SamplerOptions sampler = ToSampler(c, run);
  // each throw cut at its tracking losses (sampling.max_gap_ms), each stretch sampled afresh;
  // `sampled` keeps one track per throw (the stretches joined) for rates and plots
  auto joined = [](const std::vector<std::vector<Track>>& throws) {
    std::vector<Track> out;
    out.reserve(throws.size());
    for (const auto& stretches : throws) out.push_back(JoinStretches(stretches));
    return out;
  };
  if (!tracks.empty()) {
    w.sampled_stretches = SampleStretches(tracks, sampler, MaxGapUs(c));
    w.sampled = joined(w.sampled_stretches);
    w.synthetic = BuildDataset(w.sampled_stretches, SyntheticDataset(c, run));
  }
  if (!recorded.empty()) {
    const DatasetOptions d = RecordedDataset(c, run);
    w.recorded_stretches = SampleStretches(recorded, sampler, MaxGapUs(c));
    const auto& stretches = w.recorded_stretches;
    w.recorded_sampled = joined(stretches);
    // ids 2 i as BuildDataset gives throw i (2 i + 1 is its flip): the statistics group windows
    // by id / 2, so consecutive ids would pair two different recorded throws into one cluster
    std::vector<Track> flat;
    std::vector<int32_t> ids;
    for (size_t i = 0; i < stretches.size(); ++i) {
      for (const Track& s : stretches[i]) {
        flat.push_back(s);
        ids.push_back(static_cast<int32_t>(2 * i));
      }
    }
    w.recorded_all = MakeWindows(flat, d.windows, ids);
    // the folds given (recorded.fold_lists, resolved by the study) or the seeded shuffle
    const KFoldOptions folds = RecordedFolds(c);
    const std::vector<Split> splits = c.recorded.fold_of_throw.empty()
                                          ? KFoldThrows(recorded.size(), folds)
                                          : FoldsOf(c.recorded.fold_of_throw, folds);
    for (const Split& fold : splits) {
      // a fold whose training throws give no window (windows longer than the recorded
      // trajectories) stays empty: its stages report it as skipped
      try {
        w.recorded_folds.push_back(BuildDataset(stretches, fold, d));
      } catch (const Error&) {
        Dataset empty;
        empty.split = fold;
        w.recorded_folds.push_back(std::move(empty));
      }
    }
  }
  return w;
}

WindowSet SelectTrajectory(const WindowSet& set, int32_t trajectory) {
  WindowSet out;
  out.w_in = set.w_in;
  out.w_out = set.w_out;
  out.normalization = set.normalization;
  out.normalized = set.normalized;
  const size_t in = static_cast<size_t>(set.w_in) * 3, tg = static_cast<size_t>(set.w_out) * 3;
  for (size_t i = 0; i < set.size(); ++i) {
    if (set.trajectory[i] != trajectory) continue;
    out.inputs.insert(out.inputs.end(), set.input(i), set.input(i) + in);
    out.targets.insert(out.targets.end(), set.target(i), set.target(i) + tg);
    out.trajectory.push_back(trajectory);
    out.t_now_us.push_back(set.t_now_us[i]);
  }
  return out;
}

json RunInputsJson(const std::string& tracks_hash, const std::string& recorded_hash) {
  return {{"tracks", tracks_hash}, {"recorded", recorded_hash}};
}

json RunOptionsJson(const BenchConfig& c, const RunSpec& run) {
  const KFoldOptions folds = RecordedFolds(c);
  json out = {{"sampler", ToSampler(c, run)},
              {"max_gap_ms", c.sampling.max_gap_ms},
              {"synthetic_dataset", SyntheticDataset(c, run)},
              {"recorded_dataset", RecordedDataset(c, run)},
              {"recorded_folds",
               {{"folds", folds.folds},
                {"validation_fraction", folds.validation_fraction},
                {"seed", folds.seed}}}};
  // given folds change every fold's split (the shuffle's keys stay as they were)
  if (!c.recorded.fold_of_throw.empty()) out["recorded_folds"]["given"] = c.recorded.fold_of_throw;
  return out;
}

RunSpec MainRun(const BenchConfig& c) {
  return {"spatial", c.windows.sweep_d_px, c.windows.w_in, c.windows.w_out};
}

std::vector<RunSlot> StudySlots(const BenchConfig& c) {
  std::vector<RunSlot> slots;
  slots.push_back({"main", MainRun(c), false});
  for (int w_out : c.windows.w_out_sweep)
    slots.push_back({"fig4a", {"spatial", c.windows.sweep_d_px, c.windows.w_in, w_out}, false});
  for (int w_in : c.windows.w_in_sweep)
    slots.push_back({"fig4b", {"spatial", c.windows.sweep_d_px, w_in, c.windows.w_out}, false});
  for (double d : c.sampling.spatial_d_px) slots.push_back({"fig5a", {"spatial", d, 0, 0}, true});
  for (double f : c.sampling.fixed_f_ms) slots.push_back({"fig5a", {"fixed", f, 0, 0}, true});
  return slots;
}

// The paper's Fig. 5a compares strategies over the same time spans: w = duration x mean rate.
RunSpec ResolveSlot(const BenchConfig& c, const RunSlot& slot, const std::vector<Track>& tracks) {
  if (!slot.same_time_span) return slot.spec;
  RunSpec spec = slot.spec;
  const double rate_hz = ComputeRateStats(SampleTracks(tracks, ToSampler(c, spec))).mean_hz;
  spec.w_in =
      std::max(2, static_cast<int>(std::lround(c.sampling.input_window_ms * rate_hz / 1e3)));
  spec.w_out =
      std::max(1, static_cast<int>(std::lround(c.sampling.output_window_ms * rate_hz / 1e3)));
  return spec;
}

}  // namespace evtraj::study
