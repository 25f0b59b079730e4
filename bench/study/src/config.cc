#include "evtraj/study/config.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/json_fields.h"
#include "evtraj/study/options_json.h"
#include "evtraj/study/recorded_lists.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Fields = JsonFields;

// An optional non-empty array of distinct seeds.
void ReadSeeds(Fields& f, std::vector<uint64_t>* out) {
  const json* v = f.Get("seeds");
  if (v == nullptr) return;
  if (!v->is_array() || v->empty()) f.Bad(f.PathOf("seeds"), *v, "a non-empty array of seeds");
  for (size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_number_unsigned())
      f.Bad(f.PathOf("seeds") + "/" + std::to_string(i), (*v)[i], "a non-negative integer seed");
    out->push_back((*v)[i].get<uint64_t>());
  }
  const std::set<uint64_t> unique(out->begin(), out->end());
  if (unique.size() != out->size()) f.BadMessage(f.PathOf("seeds"), "values must be distinct");
}

fs::path Resolve(const fs::path& base_dir, const std::string& text) {
  const fs::path p(text);
  return (p.is_absolute() ? p : base_dir / p).lexically_normal();
}

void ParseSplit(Fields f, const DatasetConfig& dataset, SplitConfig* split) {
  const json* train = f.Get("train");
  const json* validation = f.Get("validation");
  const json* test = f.Get("test");
  if (!train && !validation && !test) {
    // the paper's proportions at any size: 94% / 4% / 2%
    split->fractions = true;
    split->train = 0.94;
    split->validation = 0.04;
    split->test = 0.02;
    f.Finish();
    return;
  }
  if (!train || !validation || !test) {
    f.BadMessage(f.path(), "give all of train, validation and test");
  }
  const bool counts =
      train->is_number_integer() && validation->is_number_integer() && test->is_number_integer();
  split->fractions = !counts;
  const int n = dataset.trajectories();
  if (counts) {
    int c[3] = {0, 0, 0};
    f.Int("train", 1, n, &c[0]);
    f.Int("validation", 1, n, &c[1]);
    f.Int("test", 1, n, &c[2]);
    if (c[0] + c[1] + c[2] != n) {
      f.BadMessage(f.path(), "counts " + std::to_string(c[0]) + " + " + std::to_string(c[1]) +
                                 " + " + std::to_string(c[2]) + " must add up to the " +
                                 std::to_string(n) + " trajectories (dataset throws" +
                                 (dataset.flips ? " x 2 with flips)" : ")"));
    }
    if (dataset.flips && (c[0] % 2 || c[1] % 2 || c[2] % 2)) {
      f.BadMessage(f.path(),
                   "with flips a throw and its flip share a split, so counts must "
                   "be even");
    }
    split->train = c[0];
    split->validation = c[1];
    split->test = c[2];
  } else {
    f.Number("train", Interval{0, 1, true}, &split->train);
    f.Number("validation", Interval{0, 1, true}, &split->validation);
    f.Number("test", Interval{0, 1, true}, &split->test);
    if (std::abs(split->train + split->validation + split->test - 1) > 1e-9) {
      f.BadMessage(f.path(), "fractions must add up to 1");
    }
  }
  f.Finish();
}

}  // namespace

double SplitConfig::train_fraction() const { return train / (train + validation + test); }
double SplitConfig::validation_fraction() const { return validation / (train + validation + test); }

BenchConfig ParseBenchConfig(const std::string& text, const std::string& source,
                             const fs::path& base_dir) {
  const json root = ParseJsonText(text, source);
  BenchConfig c;
  Fields top(root, "", source);
  const json* name = top.Get("name");
  if (!name) top.BadMessage("/name", "missing (the study's name, e.g. \"default\")");
  top.String("name", {}, &c.name);
  for (char ch : c.name) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') {
      top.Bad("/name", *name, "a name of letters, digits, '_' and '-' (it names results/<name>/)");
    }
  }
  if (!top.Has("scene")) top.BadMessage("/scene", "missing (path of the scene file)");
  top.String("scene", {}, &c.scene_text);
  c.scene = Resolve(base_dir, c.scene_text);

  {
    Fields f = top.ObjectOrEmpty("dataset");
    f.Int("throws", 1, 100000, &c.dataset.throws);
    f.Seed("seed", &c.dataset.seed);
    ReadSeeds(f, &c.dataset.seeds);
    f.Bool("flips", &c.dataset.flips);
    f.Int("threads", 1, 256, &c.dataset.threads);
    f.Finish();
  }
  ParseSplit(top.ObjectOrEmpty("split"), c.dataset, &c.split);
  if (const json* e = top.Get("emulation")) {
    if (!e->is_object()) top.Bad("/emulation", *e, "an object");
    json options = *e;
    if (options.contains("enabled")) {
      if (!options["enabled"].is_boolean())
        top.Bad("/emulation/enabled", options["enabled"], "true or false");
      c.emulation.enabled = options["enabled"].get<bool>();
      options.erase("enabled");
    }
    c.emulation.options = ReadOptions<emulator::EmulationOptions>(options, source, "/emulation");
  }
  if (const json* t = top.Get("tracker"))
    c.tracker = ReadOptions<TrackerOptions>(*t, source, "/tracker");
  if (top.Has("tracker_bias")) {
    top.String("tracker_bias", {}, &c.tracker_bias_text);
    if (c.tracker_bias_text.empty())
      top.BadMessage("/tracker_bias", "empty (the path of a bias field, or leave it out)");
    c.tracker_bias = Resolve(base_dir, c.tracker_bias_text);
  }
  {
    Fields f = top.ObjectOrEmpty("windows");
    f.Int("w_in", 2, 1000, &c.windows.w_in);
    f.Int("w_out", 1, 1000, &c.windows.w_out);
    f.Ints("w_out_sweep", 1, 1000, &c.windows.w_out_sweep);
    f.Ints("w_in_sweep", 2, 1000, &c.windows.w_in_sweep);
    f.Number("sweep_d_px", Interval{0, 1000, true}, &c.windows.sweep_d_px);
    f.Int("sweep_seeds", 0, 1000, &c.windows.sweep_seeds);
    f.Finish();
  }
  {
    Fields f = top.ObjectOrEmpty("sampling");
    f.Numbers("spatial_d_px", Interval{0, 1000, true}, &c.sampling.spatial_d_px);
    f.Numbers("fixed_f_ms", Interval{0, 10000, true}, &c.sampling.fixed_f_ms);
    f.Number("input_window_ms", Interval{0, 100000, true}, &c.sampling.input_window_ms);
    f.Number("output_window_ms", Interval{0, 100000, true}, &c.sampling.output_window_ms);
    f.String("spatial_mode", {"crossing", "first-past"}, &c.sampling.spatial_mode);
    f.Number("max_gap_ms", Interval{0, 100000}, &c.sampling.max_gap_ms);
    f.Finish();
  }
  {
    Fields f = top.ObjectOrEmpty("training");
    f.Int("epochs", 1, 100000, &c.training.epochs);
    f.Int("batch", 1, 1 << 20, &c.training.batch);
    f.Number("learning_rate", Interval{0, 10, true}, &c.training.learning_rate);
    f.Int("hidden", 1, 4096, &c.training.hidden);
    f.String("decoder", {"repeat", "ar", "zeros"}, &c.training.decoder);
    f.Seed("seed", &c.training.seed);
    ReadSeeds(f, &c.training.seeds);
    f.Int("threads", 1, 256, &c.training.threads);
    f.Finish();
  }
  {
    Fields f = top.ObjectOrEmpty("baselines");
    f.Bool("enabled", &c.baselines.enabled);
    f.Number("restitution", Interval{0, 1, false}, &c.baselines.restitution);
    f.Finish();
  }
  {
    Fields f = top.ObjectOrEmpty("recorded");
    if (const json* v = f.Get("enabled")) {
      if (v->is_boolean()) {
        c.recorded.mode = v->get<bool>() ? "on" : "off";
      } else if (*v == "auto") {
        c.recorded.mode = "auto";
      } else {
        f.Bad(f.PathOf("enabled"), *v, "true, false or \"auto\"");
      }
    }
    f.String("path", {}, &c.recorded.path_text);
    f.String("holdout", {}, &c.recorded.holdout_text);
    f.Int("folds", 2, 70, &c.recorded.folds);
    if (const json* lists = f.Get("fold_lists")) {
      if (!lists->is_array() || lists->size() < 2)
        f.Bad(f.PathOf("fold_lists"), *lists, "an array of at least 2 list files, one per fold");
      for (size_t k = 0; k < lists->size(); ++k) {
        const json& v = (*lists)[k];
        if (!v.is_string() || v.get<std::string>().empty())
          f.Bad(f.PathOf("fold_lists") + "/" + std::to_string(k), v, "a list file's path");
        c.recorded.fold_lists_text.push_back(v.get<std::string>());
      }
      if (f.Has("folds") && c.recorded.folds != static_cast<int>(lists->size()))
        f.BadMessage(f.PathOf("folds"), "folds must be the number of fold_lists (" +
                                            std::to_string(lists->size()) + ") or absent");
      c.recorded.folds = static_cast<int>(lists->size());
    }
    f.Ints("only_folds", 0, c.recorded.folds - 1, &c.recorded.only_folds);
    f.Bool("cross_validation", &c.recorded.cross_validation);
    f.Number("validation_fraction", Interval{0, 0.5, false}, &c.recorded.validation_fraction);
    {
      Fields t = f.ObjectOrEmpty("finetune");
      t.Numbers("learning_rates", Interval{0, 1, true}, &c.recorded.finetune_learning_rates);
      if (c.recorded.finetune_learning_rates.empty())
        t.BadMessage(t.PathOf("learning_rates"), "give at least one learning rate");
      t.Int("epochs", 0, 100000, &c.recorded.finetune_epochs);
      {
        Fields pauses = t.ObjectOrEmpty("pauses");
        pauses.Number("per_throw", Interval{0, 100}, &c.recorded.finetune_pauses_per_throw);
        pauses.Number("min_ms", Interval{0, 1e5, true}, &c.recorded.finetune_pause_min_ms);
        pauses.Number("max_ms", Interval{0, 1e5, true}, &c.recorded.finetune_pause_max_ms);
        if (c.recorded.finetune_pause_max_ms < c.recorded.finetune_pause_min_ms)
          pauses.BadMessage(pauses.PathOf("max_ms"), "max_ms must be >= min_ms");
        pauses.Number("learning_rate", Interval{0, 1, true},
                      &c.recorded.finetune_pause_learning_rate);
        pauses.Finish();
      }
      t.Finish();
    }
    c.recorded.path = Resolve(base_dir, c.recorded.path_text);
    const bool exists = fs::is_directory(c.recorded.path);
    if (c.recorded.mode == "on" && !exists) {
      f.BadMessage(f.PathOf("path"), "recorded trajectories required but " +
                                         c.recorded.path.string() + " is not a directory");
    }
    c.recorded.enabled = c.recorded.mode == "on" || (c.recorded.mode == "auto" && exists);
    if (!c.recorded.holdout_text.empty()) {
      c.recorded.holdout = Resolve(base_dir, c.recorded.holdout_text);
      if (c.recorded.enabled && !fs::is_regular_file(c.recorded.holdout))
        f.BadMessage(f.PathOf("holdout"), c.recorded.holdout.string() +
                                              " is not a file; expected a list of recorded file "
                                              "names, one per line");
    }
    for (size_t k = 0; k < c.recorded.fold_lists_text.size(); ++k) {
      c.recorded.fold_lists.push_back(Resolve(base_dir, c.recorded.fold_lists_text[k]));
      if (c.recorded.enabled && !fs::is_regular_file(c.recorded.fold_lists.back()))
        f.BadMessage(f.PathOf("fold_lists") + "/" + std::to_string(k),
                     c.recorded.fold_lists.back().string() +
                         " is not a file; expected a list of recorded file names, one per line");
    }
    // resolved here, so every consumer of the config (study, plan tasks, export) has the same
    // folds and a bad list fails before any work
    if (c.recorded.enabled && !c.recorded.fold_lists.empty()) {
      std::vector<std::string> names;
      ReadRecordedTrajectories(c.recorded.path, &names);
      c.recorded.fold_of_throw = FoldOfThrows(c.recorded.fold_lists, names);
    }
    f.Finish();
  }
  {
    Fields f = top.ObjectOrEmpty("statistics");
    f.Int("resamples", 100, 1000000, &c.statistics.resamples);
    f.Number("level", Interval{0.5, 0.999, false}, &c.statistics.level);
    f.Seed("seed", &c.statistics.seed);
    f.Number("alpha", Interval{0, 0.5, true}, &c.statistics.alpha);
    f.Finish();
  }
  {
    Fields f = top.ObjectOrEmpty("endpoint");
    f.Bool("enabled", &c.endpoint.enabled);
    f.Int("w_in", 1, 10000, &c.endpoint.w_in);
    f.Int("hidden", 1, 4096, &c.endpoint.hidden);
    f.Int("epochs", 0, 100000, &c.endpoint.epochs);
    f.Number("compare_fixed_f_ms", Interval{0, 1000, true}, &c.endpoint.compare_fixed_f_ms);
    f.Finish();
  }
  top.Finish();
  return c;
}

BenchConfig LoadBenchConfig(const fs::path& path) {
  BenchConfig c = ParseBenchConfig(ReadFile(path), path.string(), path.parent_path());
  c.source = path;
  return c;
}

json BenchConfig::EmulationJson() const {
  json out = emulation.options;
  out["enabled"] = emulation.enabled;
  return out;
}

BenchConfig BenchConfig::ForDatasetSeed(uint64_t seed) const {
  BenchConfig c = *this;
  c.dataset.seed = seed;
  c.dataset.seeds.clear();
  return c;
}

bool RecordedConfig::RunsFold(int k) const {
  return only_folds.empty() ||
         std::find(only_folds.begin(), only_folds.end(), k) != only_folds.end();
}

std::vector<uint64_t> BenchConfig::RunSeeds(bool window_sweep_only) const {
  std::vector<uint64_t> seeds = training.AllSeeds();
  if (window_sweep_only && windows.sweep_seeds > 0 &&
      windows.sweep_seeds < static_cast<int>(seeds.size()))
    seeds.resize(static_cast<size_t>(windows.sweep_seeds));
  return seeds;
}

json BenchConfig::ToJson() const {
  json split_json = {
      {"train", split.train}, {"validation", split.validation}, {"test", split.test}};
  if (!split.fractions) {
    split_json = {{"train", static_cast<int>(split.train)},
                  {"validation", static_cast<int>(split.validation)},
                  {"test", static_cast<int>(split.test)}};
  }
  json out = {
      {"name", name},
      {"scene", scene_text},
      {"dataset",
       {{"throws", dataset.throws},
        {"seed", dataset.seed},
        {"seeds", dataset.AllSeeds()},
        {"flips", dataset.flips},
        {"threads", dataset.threads}}},
      {"split", split_json},
      {"emulation", EmulationJson()},
      {"tracker", tracker},
      {"windows",
       {{"w_in", windows.w_in},
        {"w_out", windows.w_out},
        {"w_out_sweep", windows.w_out_sweep},
        {"w_in_sweep", windows.w_in_sweep},
        {"sweep_d_px", windows.sweep_d_px},
        {"sweep_seeds", windows.sweep_seeds}}},
      {"sampling",
       {{"spatial_d_px", sampling.spatial_d_px},
        {"fixed_f_ms", sampling.fixed_f_ms},
        {"input_window_ms", sampling.input_window_ms},
        {"output_window_ms", sampling.output_window_ms},
        {"spatial_mode", sampling.spatial_mode},
        {"max_gap_ms", sampling.max_gap_ms}}},
      {"training",
       {{"epochs", training.epochs},
        {"batch", training.batch},
        {"learning_rate", training.learning_rate},
        {"hidden", training.hidden},
        {"decoder", training.decoder},
        {"seed", training.seed},
        {"seeds", training.AllSeeds()},
        {"threads", training.threads}}},
      {"baselines", {{"enabled", baselines.enabled}, {"restitution", baselines.restitution}}},
      {"recorded",
       {{"enabled", recorded.mode == "auto" ? json("auto") : json(recorded.mode == "on")},
        {"path", recorded.path_text},
        {"folds", recorded.folds},
        {"cross_validation", recorded.cross_validation},
        {"validation_fraction", recorded.validation_fraction},
        {"finetune",
         {{"learning_rates", recorded.finetune_learning_rates},
          {"epochs", recorded.finetune_epochs},
          {"pauses",
           {{"per_throw", recorded.finetune_pauses_per_throw},
            {"min_ms", recorded.finetune_pause_min_ms},
            {"max_ms", recorded.finetune_pause_max_ms},
            {"learning_rate", recorded.finetune_pause_learning_rate}}}}}}},
      {"statistics",
       {{"resamples", statistics.resamples},
        {"level", statistics.level},
        {"seed", statistics.seed},
        {"alpha", statistics.alpha}}},
      {"endpoint",
       {{"enabled", endpoint.enabled},
        {"w_in", endpoint.w_in},
        {"hidden", endpoint.hidden},
        {"epochs", endpoint.epochs},
        {"compare_fixed_f_ms", endpoint.compare_fixed_f_ms}}},
  };
  if (!recorded.holdout_text.empty()) out["recorded"]["holdout"] = recorded.holdout_text;
  if (!recorded.fold_lists_text.empty()) out["recorded"]["fold_lists"] = recorded.fold_lists_text;
  if (!recorded.only_folds.empty()) out["recorded"]["only_folds"] = recorded.only_folds;
  if (!tracker_bias_text.empty()) out["tracker_bias"] = tracker_bias_text;
  return out;
}

}  // namespace evtraj::study
