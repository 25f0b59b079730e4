#include "evtraj/study/study_results.h"

#include "evtraj/core/util/error.h"

namespace evtraj::study {

using json = nlohmann::json;

namespace {

// A view of one object of results.json at `path`. Absent members keep their defaults; a null
// number is NaN (JSON has no NaN: nlohmann writes it as null); any other type mismatch is an
// error naming the path. (nlohmann's NLOHMANN_DEFINE_TYPE_* macros would throw on those nulls.)
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) Fail(path_, "an object", j_);
  }
  bool Has(const char* key) const { return j_.contains(key) && !j_.at(key).is_null(); }
  Reader Child(const char* key) const { return Reader(j_.at(key), path_ + "/" + key); }
  const json& Raw(const char* key) const { return j_.at(key); }
  std::string PathOf(const std::string& key) const { return path_ + "/" + key; }

  void Num(const char* key, double* out) const {
    if (!j_.contains(key)) return;
    const json& v = j_.at(key);
    if (v.is_null()) {
      *out = NAN;
      return;
    }
    if (!v.is_number()) Fail(PathOf(key), "a number", v);
    *out = v.get<double>();
  }
  template <typename Int>
  void Integer(const char* key, Int* out) const {
    if (!j_.contains(key)) return;
    const json& v = j_.at(key);
    if (!v.is_number_integer()) Fail(PathOf(key), "an integer", v);
    *out = v.get<Int>();
  }
  void Str(const char* key, std::string* out) const {
    if (!j_.contains(key)) return;
    if (!j_.at(key).is_string()) Fail(PathOf(key), "a string", j_.at(key));
    *out = j_.at(key).get<std::string>();
  }
  void Numbers(const char* key, std::vector<double>* out) const {
    if (!j_.contains(key)) return;
    const json& v = j_.at(key);
    if (!v.is_array()) Fail(PathOf(key), "an array of numbers", v);
    out->clear();
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_null() && !v[i].is_number())
        Fail(PathOf(key) + "/" + std::to_string(i), "a number", v[i]);
      out->push_back(v[i].is_null() ? NAN : v[i].get<double>());
    }
  }
  void Strings(const char* key, std::vector<std::string>* out) const {
    if (!j_.contains(key)) return;
    const json& v = j_.at(key);
    if (!v.is_array()) Fail(PathOf(key), "an array of strings", v);
    out->clear();
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_string()) Fail(PathOf(key) + "/" + std::to_string(i), "a string", v[i]);
      out->push_back(v[i].get<std::string>());
    }
  }
  // Each member of object `key` read by `read` into (*out)[name].
  template <typename T, typename F>
  void Map(const char* key, std::map<std::string, T>* out, F read) const {
    if (!j_.contains(key)) return;
    const Reader m = Child(key);
    for (const auto& [name, value] : m.j_.items())
      if (value.is_object()) read(Reader(value, m.PathOf(name)), &(*out)[name]);
  }
  // Each element of array `key` read by `read`.
  template <typename T, typename F>
  void List(const char* key, std::vector<T>* out, F read) const {
    if (!j_.contains(key)) return;
    const json& v = j_.at(key);
    if (!v.is_array()) Fail(PathOf(key), "an array", v);
    for (size_t i = 0; i < v.size(); ++i) {
      out->emplace_back();
      read(Reader(v[i], PathOf(key) + "/" + std::to_string(i)), &out->back());
    }
  }

  [[noreturn]] static void Fail(const std::string& path, const char* expected, const json& v) {
    throw Error("results.json: " + path + ": expected " + expected + " (found " +
                v.dump().substr(0, 40) + ")");
  }

 private:
  const json& j_;
  std::string path_;
};

void Read(const Reader& r, IntervalResult* o) {
  r.Num("value", &o->value);
  r.Num("ci_low", &o->ci_low);
  r.Num("ci_high", &o->ci_high);
  r.Num("level", &o->level);
  r.Integer("throws", &o->throws);
}

void Read(const Reader& r, SpreadResult* o) {
  r.Num("mean", &o->mean);
  r.Num("std", &o->std);
  r.Num("min", &o->min);
  r.Num("max", &o->max);
  r.Num("median", &o->median);
  r.Integer("n", &o->n);
  r.Numbers("per_seed", &o->per_seed);
}

void Read(const Reader& r, WindowTypeResult* o) {
  r.Integer("windows", &o->windows);
  r.Integer("throws", &o->throws);
  if (r.Has("spatial_rmse_px")) Read(r.Child("spatial_rmse_px"), &o->spatial_rmse_px);
  if (r.Has("temporal_rmse_ms")) Read(r.Child("temporal_rmse_ms"), &o->temporal_rmse_ms);
}

void Read(const Reader& r, ScoreResult* o) {
  r.Num("spatial_rmse_px", &o->spatial_rmse_px);
  r.Num("temporal_rmse_ms", &o->temporal_rmse_ms);
  r.Num("final_spatial_rmse_px", &o->final_spatial_rmse_px);
  r.Num("final_temporal_rmse_ms", &o->final_temporal_rmse_ms);
  r.Integer("windows", &o->windows);
  r.Integer("evaluations", &o->evaluations);
  r.Map("over", &o->over, [](const Reader& c, SpreadResult* s) { Read(c, s); });
  r.Map("pooled", &o->pooled, [](const Reader& c, IntervalResult* s) { Read(c, s); });
  if (r.Has("stats")) {
    const Reader s = r.Child("stats");
    if (s.Has("spatial_rmse_px")) Read(s.Child("spatial_rmse_px"), &o->stats.spatial_rmse_px);
    if (s.Has("temporal_rmse_ms")) Read(s.Child("temporal_rmse_ms"), &o->stats.temporal_rmse_ms);
    s.Integer("windows", &o->stats.windows);
    s.Map("by_window_type", &o->stats.by_window_type,
          [](const Reader& c, WindowTypeResult* t) { Read(c, t); });
  }
}

void Read(const Reader& r, RateResult* o) {
  r.Num("mean_hz", &o->mean_hz);
  r.Num("median_instant_hz", &o->median_instant_hz);
  r.Num("std_hz", &o->std_hz);
  r.Integer("samples", &o->samples);
  r.Integer("trajectories", &o->trajectories);
}

void Read(const Reader& r, RunResult* o) {
  r.Str("label", &o->label);
  r.Str("strategy", &o->strategy);
  r.Num("parameter", &o->parameter);
  r.Integer("w_in", &o->w_in);
  r.Integer("w_out", &o->w_out);
  if (r.Has("rates")) Read(r.Child("rates"), &o->rates);
  if (r.Has("skipped")) {
    const json& s = r.Raw("skipped");
    o->skipped = s.is_string() ? s.get<std::string>() : s.dump();
  }
  r.Map("test", &o->test, [](const Reader& c, ScoreResult* s) { Read(c, s); });
  r.Map("recorded", &o->recorded, [](const Reader& c, ScoreResult* s) { Read(c, s); });
}

void Read(const Reader& r, RateTableResult* o) {
  r.Str("dataset", &o->dataset);
  r.List("rows", &o->rows, [](const Reader& c, RateRowResult* row) {
    c.Str("strategy", &row->strategy);
    c.Num("D_px", &row->D_px);
    c.Num("mean_hz", &row->mean_hz);
    c.Num("std_hz", &row->std_hz);
    c.Num("paper_mean_hz", &row->paper_mean_hz);
    c.Num("paper_std_hz", &row->paper_std_hz);
    c.Integer("trajectories", &row->trajectories);
  });
}

void Read(const Reader& r, QuantilesResult* o) {
  r.Num("median", &o->median);
  r.Num("p10", &o->p10);
  r.Num("p90", &o->p90);
  r.Integer("n", &o->n);
}

void Read(const Reader& r, ShapeResult* o, const json& raw) {
  r.Integer("trajectories", &o->trajectories);
  for (const auto& [name, value] : raw.items())
    if (value.is_object()) Read(Reader(value, r.PathOf(name)), &o->fields[name]);
}

void Read(const Reader& r, FidelityRowResult* o) {
  r.Str("statistic", &o->statistic);
  r.Str("unit", &o->unit);
  if (r.Has("synthetic")) Read(r.Child("synthetic"), &o->synthetic);
  if (r.Has("recorded")) Read(r.Child("recorded"), &o->recorded);
  r.Num("ks_p", &o->ks_p);
  r.Num("ks_statistic", &o->ks_statistic);
  r.Str("missing", &o->missing);
}

void Read(const Reader& r, SimToRealResult* o, const json& raw) {
  r.Str("label", &o->label);
  if (raw.contains("training_seeds")) {
    std::vector<double> seeds;
    r.Numbers("training_seeds", &seeds);
    o->training_seeds = std::max<size_t>(1, seeds.size());
  }
  r.List("folds", &o->folds, [](const Reader& c, SimToRealFoldResult* f) {
    c.Integer("fold", &f->fold);
    c.Num("finetune_learning_rate", &f->finetune_learning_rate);
    c.Numbers("finetune_learning_rates", &f->finetune_learning_rates);
  });
  for (const auto& [name, value] : raw.items())
    if (value.is_object() && value.contains("spatial_rmse_px"))
      Read(Reader(value, r.PathOf(name)), &o->models[name]);
  if (r.Has("along_the_track")) {
    const Reader t = r.Child("along_the_track");
    AlongTheTrackResult& a = o->along_the_track;
    t.Integer("entry_windows_per_track", &a.entry_windows_per_track);
    t.Num("entry_share_of_synthetic_excess", &a.entry_share_of_synthetic_excess);
    if (t.Has("windows")) {
      t.Child("windows").Integer("entry", &a.entry_windows);
      t.Child("windows").Integer("rest", &a.rest_windows);
    }
    if (t.Has("rmse_px"))
      for (const auto& [model, parts] : t.Raw("rmse_px").items()) {
        const Reader m(parts, t.PathOf("rmse_px/" + model));
        m.Num("entry", &a.entry_rmse_px[model]);
        m.Num("rest", &a.rest_rmse_px[model]);
        m.Num("all", &a.all_rmse_px[model]);
      }
  }
  if (r.Has("excess_by_throw")) {
    const Reader e = r.Child("excess_by_throw");
    e.Str("a", &o->excess_by_throw.a);
    e.Str("b", &o->excess_by_throw.b);
    e.Integer("throws", &o->excess_by_throw.throws);
    e.List("rows", &o->excess_by_throw.rows, [](const Reader& c, ExcessRowResult* row) {
      c.Str("statistic", &row->statistic);
      c.Str("unit", &row->unit);
      c.Num("synthetic_median", &row->synthetic_median);
      auto association = [&](const char* key, ThrowAssociationResult* a) {
        if (!c.Has(key)) return;
        const Reader x = c.Child(key);
        x.Num("rho", &a->rho);
        x.Num("ci_low", &a->ci_low);
        x.Num("ci_high", &a->ci_high);
        x.Num("p", &a->p);
        x.Num("p_holm", &a->p_holm);
        x.Integer("throws", &a->throws);
      };
      association("value", &row->value);
      association("distance", &row->distance);
    });
  }
}

void Read(const Reader& r, ComparisonResult* o) {
  r.Str("name", &o->name);
  r.Str("a", &o->a);
  r.Str("b", &o->b);
  r.Str("verdict", &o->verdict);
  r.Integer("throws", &o->throws);
  r.Str("note", &o->note);
  if (r.Has("comparison")) {
    const Reader c = r.Child("comparison");
    o->tested = true;
    if (c.Has("difference")) Read(c.Child("difference"), &o->difference);
    if (c.Has("wilcoxon")) c.Child("wilcoxon").Num("p", &o->wilcoxon_p);
  }
  if (r.Has("per_throw")) {
    r.Child("per_throw").Integer("a_better", &o->a_better_throws);
    r.Child("per_throw").Num("median_ratio", &o->median_ratio);
  }
  if (r.Has("pooled_rmse_px")) {
    r.Child("pooled_rmse_px").Num("a", &o->pooled_a);
    r.Child("pooled_rmse_px").Num("b", &o->pooled_b);
  }
}

}  // namespace

double ScoreResult::Spread(const std::string& metric) const {
  const auto it = over.find(metric);
  return it == over.end() || it->second.n < 2 ? 0 : it->second.std;
}

const IntervalResult* ScoreResult::SpatialInterval() const {
  if (const auto it = pooled.find("spatial"); it != pooled.end()) return &it->second;
  if (stats.windows > 0) return &stats.spatial_rmse_px;
  return nullptr;
}

const ScoreResult* RunResult::Score(const std::string& set, const std::string& predictor) const {
  const std::map<std::string, ScoreResult>& scores = set == "test" ? test : recorded;
  const auto it = scores.find(predictor);
  return it == scores.end() ? nullptr : &it->second;
}

const RunResult& StudyResults::Run(const std::string& label) const {
  const auto it = runs.find(label);
  EVTRAJ_CHECK(it != runs.end(), "results.json: /runs has no run '", label, "'");
  return it->second;
}

StudyResults ParseStudyResults(const json& results) {
  const Reader r(results, "");
  StudyResults s;
  r.Str("program_version", &s.program_version);
  r.Str("main_run", &s.main_run);
  if (r.Has("figures")) {
    const Reader f = r.Child("figures");
    for (const char* fig : {"fig4a", "fig4b", "fig5a"}) f.Strings(fig, &s.figures[fig]);
  }
  r.Map("runs", &s.runs, [](const Reader& c, RunResult* run) { Read(c, run); });
  r.Map("recorded_fig5a", &s.recorded_fig5a, [](const Reader& c, RunResult* run) { Read(c, run); });
  if (r.Has("rates")) {
    const Reader rates = r.Child("rates");
    if (rates.Has("synthetic")) Read(rates.Child("synthetic"), &s.rates.synthetic);
    if (rates.Has("recorded")) Read(rates.Child("recorded"), &s.rates.recorded);
  }
  if (r.Has("sim_vs_recorded")) {
    const Reader shapes = r.Child("sim_vs_recorded");
    s.has_shapes = shapes.Has("synthetic");
    if (s.has_shapes) Read(shapes.Child("synthetic"), &s.synthetic_shape, shapes.Raw("synthetic"));
    if (shapes.Has("recorded"))
      Read(shapes.Child("recorded"), &s.recorded_shape, shapes.Raw("recorded"));
  }
  if (r.Has("fidelity")) {
    s.has_fidelity = true;
    const Reader f = r.Child("fidelity");
    f.Integer("synthetic_trajectories", &s.fidelity.synthetic_trajectories);
    f.Integer("recorded_trajectories", &s.fidelity.recorded_trajectories);
    f.List("rows", &s.fidelity.rows, [](const Reader& c, FidelityRowResult* row) { Read(c, row); });
  }
  if (r.Has("sim_to_real")) {
    s.has_sim_to_real = true;
    Read(r.Child("sim_to_real"), &s.sim_to_real, r.Raw("sim_to_real"));
  }
  r.List("comparisons", &s.comparisons, [](const Reader& c, ComparisonResult* o) { Read(c, o); });
  if (r.Has("track")) {
    const Reader t = r.Child("track");
    s.track.has_tracker_error = t.Has("tracker_error_mean_px");
    t.Num("tracker_error_mean_px", &s.track.tracker_error_mean_px);
    t.Num("tracker_error_p95_px", &s.track.tracker_error_p95_px);
  }
  if (r.Has("tracking_losses")) {
    s.has_tracking_losses = true;
    const Reader l = r.Child("tracking_losses");
    l.Num("max_gap_ms", &s.tracking_losses.max_gap_ms);
    auto side = [](const Reader& c, TrackingLossSide* o) {
      c.Integer("throws", &o->throws);
      c.Integer("throws_cut", &o->throws_cut);
      c.Integer("stretches", &o->stretches);
      c.Integer("windows", &o->windows);
      c.Integer("windows_uncut", &o->windows_uncut);
    };
    side(l.Child("synthetic"), &s.tracking_losses.synthetic);
    s.tracking_losses.has_recorded = l.Has("recorded");
    if (s.tracking_losses.has_recorded) side(l.Child("recorded"), &s.tracking_losses.recorded);
  }
  if (r.Has("timings_s")) {
    const Reader t = r.Child("timings_s");
    for (const auto& [stage, seconds] : r.Raw("timings_s").items()) {
      (void)seconds;
      t.Num(stage.c_str(), &s.timings_s[stage]);
    }
  }
  if (r.Has("endpoint")) s.endpoint = r.Raw("endpoint");
  return s;
}

}  // namespace evtraj::study
