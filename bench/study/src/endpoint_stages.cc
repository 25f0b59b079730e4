#include "endpoint_stages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "evtraj/core/learn/baselines.h"
#include "evtraj/core/learn/endpoint_metrics.h"
#include "evtraj/core/learn/endpoint_model.h"
#include "evtraj/core/learn/endpoint_predictor.h"
#include "evtraj/core/learn/endpoint_windows.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/options_json.h"
#include "stage_util.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const CodeModules kEndPointCode = {"core_util",     "core_events", "core_track",    "core_learn",
                                   "stage_windows", "stage_learn", "stage_endpoint"};

// Error by time to go, pooled over throws: bins of 100 ms of the true time left.
constexpr double kToGoBinMs = 100;
constexpr int kToGoBins = 15;

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
double NumberOrNan(const json& j) { return j.is_number() ? j.get<double>() : NAN; }

int EndPointEpochs(const BenchConfig& c) {
  return c.endpoint.epochs > 0 ? c.endpoint.epochs : c.training.epochs;
}

json EndPointOptionsJson(const BenchConfig& c) {
  return {{"w_in", c.endpoint.w_in},
          {"hidden", c.endpoint.hidden},
          {"epochs", EndPointEpochs(c)},
          {"batch", c.training.batch},
          {"learning_rate", c.training.learning_rate},
          {"seed", c.training.seed},
          {"flips", c.dataset.flips},
          {"restitution", c.baselines.restitution},
          {"compare_fixed_f_ms", c.endpoint.compare_fixed_f_ms}};
}

// Sampled throws with their true end points and ids (2 throw + 1 for the flipped copy).
struct Throws {
  std::vector<Track> tracks;
  std::vector<TrackPoint> ends;
  std::vector<int32_t> ids;
};

void AddThrows(const std::vector<Track>& sampled, const std::vector<TrackPoint>& ends,
               const std::vector<int32_t>& which, bool flips, Throws* out) {
  for (int32_t i : which) {
    out->tracks.push_back(sampled[i]);
    out->ends.push_back(ends[i]);
    out->ids.push_back(2 * i);
    if (!flips) continue;
    out->tracks.push_back(FlipX(sampled[i]));
    TrackPoint e = ends[i];
    e.u_px = (kAtisWidthPx - 1) - e.u_px;
    out->ends.push_back(e);
    out->ids.push_back(2 * i + 1);
  }
}

WindowSet Windows(const Throws& t, int w_in) {
  return MakeEndPointWindows(t.tracks, w_in, t.ids, 2, t.ends);
}

// The sensor inset by the median margin of these end points (EstimateEndRegion).
EndPointRegion RegionOf(const std::vector<TrackPoint>& ends) {
  std::vector<Track> points;
  for (const TrackPoint& e : ends) points.push_back({e});
  return EstimateEndRegion(points);
}
json RegionJson(const EndPointRegion& r) {
  return {r.x_min_px, r.x_max_px, r.y_min_px, r.y_max_px};
}
EndPointRegion RegionFromJson(const json& j) {
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>(), j[3].get<double>()};
}

// Trains a direct model on `train` (validated on `validation`) and saves it to `file`.
EndPointModel TrainDirect(const StageContext& context, const WindowSet& train,
                          const WindowSet& validation, const fs::path& file, json* summary) {
  const BenchConfig& c = *context.config;
  EndPointModel model;
  model.shape.w_in = c.endpoint.w_in;
  model.shape.hidden_size = c.endpoint.hidden;
  EndPointTrainOptions o;
  o.epochs = EndPointEpochs(c);
  o.batch_windows = c.training.batch;
  o.adam.learning_rate = c.training.learning_rate;
  o.seed = c.training.seed;
  o.threads = c.training.threads;
  o.quiet = context.quiet;
  const EndPointTrainSummary s = TrainEndPointModel(train, validation, o, &model);
  SaveEndPointModel(model, file);
  *summary = {{"ok", s.ok},
              {"message", s.message},
              {"epochs", s.epochs_done},
              {"best_epoch", s.best_epoch},
              {"best_val_loss", NumberOrNull(s.best_val_loss)},
              {"train_windows", train.size()},
              {"validation_windows", validation.size()},
              {"seconds", s.seconds}};
  return model;
}

BallisticOptions FitBallisticOn(const WindowSet& train, double restitution, json* fitted) {
  BallisticOptions b;
  b.restitution = restitution;
  b.table_line_px = train.size() > 0 ? EstimateTableLinePx(train) : NAN;
  b.gravity_px_per_ms2 = train.size() > 0 ? EstimateGravityPxPerMs2(train) : NAN;
  *fitted = {{"restitution", restitution},
             {"table_line_px", NumberOrNull(b.table_line_px)},
             {"gravity_px_per_ms2", NumberOrNull(b.gravity_px_per_ms2)}};
  return b;
}

// One method's scores of test throws: per throw (endpoint_metrics.h) and the error by time to go.
struct MethodScores {
  json per_throw = json::array();
  std::array<double, kToGoBins> sum_px{};
  std::array<double, kToGoBins> count{};

  void Add(int32_t id, const Track& raw, const TrackPoint& end,
           const std::vector<EndPointPrediction>& pred) {
    const EndPointTrajectoryScore s = ScoreEndPointTrajectory(raw, pred, end);
    json parts_px = json::array(), parts_ms = json::array();
    for (int k = 0; k < kEndPointParts; ++k) {
      parts_px.push_back(NumberOrNull(s.part_error_px[k]));
      parts_ms.push_back(NumberOrNull(s.part_time_left_error_ms[k]));
    }
    per_throw.push_back({{"throw", id},
                         {"points", s.points},
                         {"answered", s.answered},
                         {"mean_px", s.mean_error_px},
                         {"mean_ms", s.mean_time_left_error_ms},
                         {"parts_px", parts_px},
                         {"parts_ms", parts_ms}});
    for (size_t i = 0; i < raw.size(); ++i) {
      const double to_go_ms = (end.t_us - raw[i].t_us) * 1e-3;
      const int bin = std::clamp(static_cast<int>(to_go_ms / kToGoBinMs), 0, kToGoBins - 1);
      const double x = pred[i].valid ? pred[i].x_px : raw[i].u_px;
      const double y = pred[i].valid ? pred[i].y_px : raw[i].v_px;
      sum_px[bin] += std::hypot(x - end.u_px, y - end.v_px);
      count[bin] += 1;
    }
  }
  json ToJson() const {
    return {{"per_throw", per_throw}, {"to_go_sum_px", sum_px}, {"to_go_count", count}};
  }
};

// Scores every method of `predictors` on the test throws (raw tracks, true ends) as they are
// seen through `sampler`, into summary[name].
void Evaluate(std::vector<std::pair<std::string, std::unique_ptr<EndPointPredictor>>>& predictors,
              const SamplerOptions& sampler_options, const std::vector<Track>& raw,
              const std::vector<TrackPoint>& ends, const std::vector<int32_t>& test, json* out) {
  const std::unique_ptr<Sampler> sampler = MakeSampler(sampler_options);
  for (auto& [name, predictor] : predictors) {
    MethodScores scores;
    for (int32_t i : test) {
      if (raw[i].size() < kEndPointMinPoints) continue;
      scores.Add(i, raw[i], ends[i], PredictAtTrackerPoints(*predictor, *sampler, raw[i]));
    }
    (*out)[name] = scores.ToJson();
  }
}

// The synthetic ends: where the ground truth leaves the sensor (its last in-view point), else
// the tracker's last point.
std::vector<TrackPoint> SyntheticEnds(const std::vector<TrackedThrow>& throws) {
  std::vector<TrackPoint> ends;
  for (const TrackedThrow& t : throws) {
    EVTRAJ_CHECK(!t.track.empty() || !t.truth.empty(), "end point: an empty synthetic throw");
    ends.push_back(t.truth.empty() ? t.track.back() : t.truth.back());
  }
  return ends;
}

StageOutput SyntheticStage(const StageContext& context, const StageOutput& tracked,
                           const std::vector<TrackedThrow>& throws, const RunWindows& main,
                           const StageOutput& synthetic_run) {
  const BenchConfig& c = *context.config;
  StageKey key = KeyOf("endpoint_synthetic",
                       {{"tracks", tracked.key.hash}, {"synthetic_run", synthetic_run.key.hash}},
                       {{"run", RunOptionsJson(c, main.run)}, {"endpoint", EndPointOptionsJson(c)}},
                       kEndPointCode);
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    const std::vector<TrackPoint> ends = SyntheticEnds(throws);
    const Split& split = main.synthetic.split;
    Throws train, validation;
    AddThrows(main.sampled, ends, split.train, c.dataset.flips, &train);
    AddThrows(main.sampled, ends, split.validation, c.dataset.flips, &validation);
    json summary;
    const EndPointModel direct =
        TrainDirect(context, Windows(train, c.endpoint.w_in), Windows(validation, c.endpoint.w_in),
                    dir / "endpoint_model.json", &summary["training"]);
    const EndPointRegion region = RegionOf(train.ends);
    summary["region_px"] = RegionJson(region);
    const BallisticOptions ballistic =
        FitBallisticOn(main.synthetic.train, c.baselines.restitution, &summary["ballistic_fitted"]);
    summary["test_throws"] = split.test;

    std::vector<std::pair<std::string, std::unique_ptr<EndPointPredictor>>> methods;
    methods.emplace_back("direct_synthetic", std::make_unique<DirectEndPointPredictor>(direct));
    methods.emplace_back("rollout_synthetic", std::make_unique<RolloutEndPointPredictor>(
                                                  LoadModel(synthetic_run.dir / "model"),
                                                  RolloutEndPointOptions{region, 20}));
    BallisticEndPointOptions b;
    b.ballistic = ballistic;
    b.region = region;
    methods.emplace_back("ballistic", std::make_unique<BallisticEndPointPredictor>(b));
    std::vector<Track> raw;
    for (const TrackedThrow& t : throws) raw.push_back(t.track);
    Evaluate(methods, ToSampler(c, main.run), raw, ends, split.test, &summary["test"]);
    return summary;
  });
}

StageOutput RecordedFoldStage(const StageContext& context, const StageOutput& synthetic_stage,
                              const StageOutput& recorded_run, const StageOutput& synthetic_run,
                              const std::vector<TrackedThrow>& throws,
                              const std::string& recorded_hash, const RunWindows& main,
                              const std::vector<Track>& recorded, int fold) {
  const BenchConfig& c = *context.config;
  json options = {
      {"run", RunOptionsJson(c, main.run)}, {"endpoint", EndPointOptionsJson(c)}, {"fold", fold}};
  StageKey key = KeyOf("endpoint_recorded",
                       {{"endpoint_synthetic", synthetic_stage.key.hash},
                        {"recorded_run", recorded_run.key.hash},
                        {"recorded", recorded_hash}},
                       std::move(options), kEndPointCode);
  return RunCached(context, std::move(key), [&](const fs::path& dir) {
    const Dataset& dataset = main.recorded_folds.at(static_cast<size_t>(fold));
    const Split& split = dataset.split;
    std::vector<TrackPoint> ends;
    for (const Track& t : recorded) ends.push_back(t.back());
    const int w_in = c.endpoint.w_in;
    Throws train, validation, synthetic_train;
    AddThrows(main.recorded_sampled, ends, split.train, c.dataset.flips, &train);
    AddThrows(main.recorded_sampled, ends, split.validation, c.dataset.flips, &validation);
    AddThrows(main.sampled, SyntheticEnds(throws), main.synthetic.split.train, c.dataset.flips,
              &synthetic_train);
    const WindowSet train_w = Windows(train, w_in), validation_w = Windows(validation, w_in);
    const WindowSet synthetic_w = Windows(synthetic_train, w_in);
    json summary = {{"fold", fold}, {"test_throws", split.test}};
    if (!context.quiet)
      std::fprintf(stderr, "end point, recorded fold %d: %zu recorded + %zu synthetic windows\n",
                   fold, train_w.size(), synthetic_w.size());
    const EndPointModel direct_recorded =
        TrainDirect(context, train_w, validation_w, dir / "endpoint_model_recorded.json",
                    &summary["training"]["recorded"]);
    const EndPointModel direct_both =
        TrainDirect(context, ConcatWindows(synthetic_w, train_w), validation_w,
                    dir / "endpoint_model_both.json", &summary["training"]["both"]);
    const EndPointModel direct_synthetic = LoadEndPointModel(synthetic_stage.dir);

    const EndPointRegion region_recorded = RegionOf(train.ends);
    const EndPointRegion region_synthetic = RegionFromJson(synthetic_stage.summary["region_px"]);
    std::vector<TrackPoint> both_ends = train.ends;
    both_ends.insert(both_ends.end(), synthetic_train.ends.begin(), synthetic_train.ends.end());
    const EndPointRegion region_both = RegionOf(both_ends);
    summary["region_px"] = {{"recorded", RegionJson(region_recorded)},
                            {"synthetic", RegionJson(region_synthetic)},
                            {"both", RegionJson(region_both)}};
    BallisticEndPointOptions b;
    b.ballistic =
        FitBallisticOn(dataset.train, c.baselines.restitution, &summary["ballistic_fitted"]);
    b.region = region_recorded;

    std::vector<std::pair<std::string, std::unique_ptr<EndPointPredictor>>> methods;
    methods.emplace_back("direct_recorded",
                         std::make_unique<DirectEndPointPredictor>(direct_recorded));
    methods.emplace_back("direct_synthetic",
                         std::make_unique<DirectEndPointPredictor>(direct_synthetic));
    methods.emplace_back("direct_both", std::make_unique<DirectEndPointPredictor>(direct_both));
    methods.emplace_back("rollout_recorded", std::make_unique<RolloutEndPointPredictor>(
                                                 LoadModel(recorded_run.dir / "model"),
                                                 RolloutEndPointOptions{region_recorded, 20}));
    methods.emplace_back("rollout_synthetic", std::make_unique<RolloutEndPointPredictor>(
                                                  LoadModel(synthetic_run.dir / "model"),
                                                  RolloutEndPointOptions{region_synthetic, 20}));
    methods.emplace_back("ballistic", std::make_unique<BallisticEndPointPredictor>(b));
    Evaluate(methods, ToSampler(c, main.run), recorded, ends, split.test, &summary["test"]);

    // Fig. 5a for the end point: the same direct model and baseline on fixed-rate samples.
    RunSpec fixed_run = main.run;
    fixed_run.strategy = "fixed";
    fixed_run.parameter = c.endpoint.compare_fixed_f_ms;
    const SamplerOptions fixed = ToSampler(c, fixed_run);
    const std::vector<Track> fixed_sampled = SampleTracks(recorded, fixed);
    Throws fixed_train, fixed_validation;
    AddThrows(fixed_sampled, ends, split.train, c.dataset.flips, &fixed_train);
    AddThrows(fixed_sampled, ends, split.validation, c.dataset.flips, &fixed_validation);
    const EndPointModel direct_fixed = TrainDirect(
        context, Windows(fixed_train, w_in), Windows(fixed_validation, w_in),
        dir / "endpoint_model_recorded_fixed.json", &summary["training"]["recorded_fixed"]);
    std::vector<std::pair<std::string, std::unique_ptr<EndPointPredictor>>> fixed_methods;
    fixed_methods.emplace_back("direct_recorded",
                               std::make_unique<DirectEndPointPredictor>(direct_fixed));
    fixed_methods.emplace_back("ballistic", std::make_unique<BallisticEndPointPredictor>(b));
    Evaluate(fixed_methods, fixed, recorded, ends, split.test, &summary["test_fixed"]);
    summary["fixed_label"] = fixed_run.Label();
    return summary;
  });
}

// Per-throw scores pooled over folds (or one stage) -> the summary row of one method.
json SummaryJson(const json& per_throw) {
  std::vector<EndPointTrajectoryScore> scores;
  for (const json& t : per_throw) {
    EndPointTrajectoryScore s;
    s.points = t["points"].get<size_t>();
    s.answered = t["answered"].get<size_t>();
    s.mean_error_px = t["mean_px"].get<double>();
    s.mean_time_left_error_ms = t["mean_ms"].get<double>();
    for (int k = 0; k < kEndPointParts; ++k) {
      s.part_error_px[k] = NumberOrNan(t["parts_px"][k]);
      s.part_time_left_error_ms[k] = NumberOrNan(t["parts_ms"][k]);
    }
    scores.push_back(s);
  }
  if (scores.empty()) return json::object();
  const EndPointSummary s = SummarizeEndPointScores(scores);
  json fifths_px = json::array(), fifths_ms = json::array();
  for (int k = 0; k < kEndPointParts; ++k) {
    fifths_px.push_back(NumberOrNull(s.part_median_error_px[k]));
    fifths_ms.push_back(NumberOrNull(s.part_median_time_left_error_ms[k]));
  }
  return {{"trajectories", s.trajectories},
          {"median_px", s.median_error_px},
          {"p90_px", s.p90_error_px},
          {"median_time_left_ms", s.median_time_left_error_ms},
          {"p90_time_left_ms", s.p90_time_left_error_ms},
          {"fifths_px", fifths_px},
          {"fifths_ms", fifths_ms}};
}

// Methods of a set of stage summaries (`part` of each), pooled: summary rows and to-go curves.
void Pool(const std::vector<json>& stages, const char* part, json* table, json* to_go) {
  std::map<std::string, json> per_throw;
  std::map<std::string, std::array<double, kToGoBins>> sum, count;
  for (const json& s : stages) {
    if (!s.contains(part)) continue;
    for (const auto& [name, m] : s[part].items()) {
      json& list = per_throw[name];
      if (list.is_null()) list = json::array();
      for (const json& t : m["per_throw"]) list.push_back(t);
      for (int b = 0; b < kToGoBins; ++b) {
        sum[name][b] += m["to_go_sum_px"][b].get<double>();
        count[name][b] += m["to_go_count"][b].get<double>();
      }
    }
  }
  for (const auto& [name, list] : per_throw) {
    (*table)[name] = SummaryJson(list);
    json curve = {
        {"to_go_ms", json::array()}, {"mean_px", json::array()}, {"points", json::array()}};
    for (int b = 0; b < kToGoBins; ++b) {
      if (count[name][b] == 0) continue;
      curve["to_go_ms"].push_back((b + 0.5) * kToGoBinMs);
      curve["mean_px"].push_back(sum[name][b] / count[name][b]);
      curve["points"].push_back(count[name][b]);
    }
    (*to_go)[name] = curve;
  }
}

// The peer's own predictions on the recorded throws with >= 10 points, scored as ours.
json PeerScores(const fs::path& recorded_dir) {
  std::vector<std::vector<std::array<double, 3>>> peer;
  const std::vector<Track> tracks = ReadRecordedTrajectories(recorded_dir, nullptr, &peer);
  MethodScores scores;
  for (size_t i = 0; i < tracks.size(); ++i) {
    if (tracks[i].size() < kEndPointMinPoints) continue;
    scores.Add(static_cast<int32_t>(i), tracks[i], tracks[i].back(),
               PeerEndPointPredictions(peer[i]));
  }
  return {{"peer", scores.ToJson()}};
}

}  // namespace

json EndPointStudy(const StageContext& context, const StageOutput& tracked,
                   const std::vector<TrackedThrow>& throws, const std::string& recorded_hash,
                   const RunWindows& main, const StageOutput& synthetic_run, json* timings) {
  const BenchConfig& c = *context.config;
  json out = {{"run", main.run.Label()}};
  const StageOutput syn = SyntheticStage(context, tracked, throws, main, synthetic_run);
  (*timings)["endpoint/synthetic"] = syn.compute_seconds;
  json table = json::object(), to_go = json::object();
  Pool({syn.summary}, "test", &table, &to_go);
  out["synthetic"] = {{"methods", table},
                      {"to_go", to_go},
                      {"training", syn.summary["training"]},
                      {"region_px", syn.summary["region_px"]}};
  if (!c.recorded.enabled || main.recorded_folds.empty()) return out;

  const std::vector<Track> recorded = ReadRecordedTrajectories(c.recorded.path);
  std::vector<json> folds = {PeerScores(c.recorded.path)};
  for (int k = 0; k < static_cast<int>(main.recorded_folds.size()); ++k) {
    if (!c.recorded.RunsFold(k)) continue;
    // the fold's recorded seq2seq model (computed, or reused, by the sim-to-real section)
    const StageOutput rec = RecordedStage(context, synthetic_run, recorded_hash, main, k);
    const StageOutput f = RecordedFoldStage(context, syn, rec, synthetic_run, throws, recorded_hash,
                                            main, recorded, k);
    (*timings)["endpoint/recorded/fold" + std::to_string(k)] = f.compute_seconds;
    folds.push_back(f.summary);
  }
  // folds[0] holds the peer's scores under "test" too, so it joins the same table.
  folds[0] = {{"test", folds[0]}};
  table = json::object();
  to_go = json::object();
  Pool(folds, "test", &table, &to_go);
  json fixed_table = json::object(), fixed_to_go = json::object();
  Pool(folds, "test_fixed", &fixed_table, &fixed_to_go);
  out["recorded"] = {{"methods", table}, {"to_go", to_go}, {"folds", main.recorded_folds.size()}};
  out["recorded_spatial_vs_fixed"] = {
      {"spatial", main.run.Label()},
      {"fixed", folds.size() > 1 ? folds[1].value("fixed_label", "") : ""},
      {"spatial_methods",
       {{"direct_recorded", table.value("direct_recorded", json::object())},
        {"ballistic", table.value("ballistic", json::object())}}},
      {"fixed_methods", fixed_table}};
  return out;
}

}  // namespace evtraj::study
