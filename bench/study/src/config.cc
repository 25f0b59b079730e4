#include "evtraj/study/config.h"

#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/json.h"
#include "evtraj/study/options_json.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string Describe(const json& v) {
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text + " (" + v.type_name() + ")";
}

// A view of one JSON object at `path` of `source`: optional members with defaults, and
// Finish() rejecting members nobody asked for.
class Fields {
 public:
  Fields(const json& value, std::string path, const std::string& source)
      : value_(&value), path_(std::move(path)), source_(&source) {
    if (!value.is_object()) Bad(path_.empty() ? "/" : path_, value, "an object");
  }

  bool Has(const std::string& key) const { return value_->contains(key); }
  std::string PathOf(const std::string& key) const { return path_ + "/" + key; }
  const std::string& path() const { return path_; }

  [[noreturn]] void Bad(const std::string& path, const json& value,
                        const std::string& expected) const {
    Fail(*source_, ": ", path, ": expected ", expected, ", got ", Describe(value));
  }
  [[noreturn]] void BadMessage(const std::string& path, const std::string& message) const {
    Fail(*source_, ": ", path, ": ", message);
  }

  void Int(const std::string& key, int lo, int hi, int* out) {
    if (const json* v = Get(key)) *out = CheckInt(*v, PathOf(key), lo, hi);
  }
  void Seed(const std::string& key, uint64_t* out) {
    if (const json* v = Get(key)) {
      if (!v->is_number_unsigned()) Bad(PathOf(key), *v, "a non-negative integer seed");
      *out = v->get<uint64_t>();
    }
  }
  // A number in (lo, hi] when lo_open, else [lo, hi].
  void Number(const std::string& key, double lo, double hi, bool lo_open, double* out) {
    if (const json* v = Get(key)) *out = CheckNumber(*v, PathOf(key), lo, hi, lo_open);
  }
  void Bool(const std::string& key, bool* out) {
    if (const json* v = Get(key)) {
      if (!v->is_boolean()) Bad(PathOf(key), *v, "true or false");
      *out = v->get<bool>();
    }
  }
  void String(const std::string& key, const std::set<std::string>& allowed, std::string* out) {
    if (const json* v = Get(key)) {
      std::string expected = "a non-empty string";
      if (!allowed.empty()) {
        expected = "one of";
        for (const auto& a : allowed) expected += " \"" + a + "\"";
      }
      if (!v->is_string() || v->get<std::string>().empty() ||
          (!allowed.empty() && !allowed.contains(v->get<std::string>()))) {
        Bad(PathOf(key), *v, expected);
      }
      *out = v->get<std::string>();
    }
  }
  void Ints(const std::string& key, int lo, int hi, std::vector<int>* out) {
    if (const json* v = Get(key)) {
      if (!v->is_array()) Bad(PathOf(key), *v, "an array of integers");
      out->clear();
      for (size_t i = 0; i < v->size(); ++i) {
        out->push_back(CheckInt((*v)[i], PathOf(key) + "/" + std::to_string(i), lo, hi));
      }
      CheckDistinct(key, *out);
    }
  }
  void Numbers(const std::string& key, double lo, double hi, bool lo_open,
               std::vector<double>* out) {
    if (const json* v = Get(key)) {
      if (!v->is_array()) Bad(PathOf(key), *v, "an array of numbers");
      out->clear();
      for (size_t i = 0; i < v->size(); ++i) {
        out->push_back(
            CheckNumber((*v)[i], PathOf(key) + "/" + std::to_string(i), lo, hi, lo_open));
      }
      CheckDistinct(key, *out);
    }
  }
  // A member object (an empty one when absent).
  Fields Object(const std::string& key) {
    static const json kEmpty = json::object();
    const json* v = Get(key);
    return Fields(v ? *v : kEmpty, PathOf(key), *source_);
  }
  const json* Get(const std::string& key) {
    used_.insert(key);
    auto it = value_->find(key);
    return it == value_->end() ? nullptr : &*it;
  }

  void Finish() const {
    for (const auto& [key, v] : value_->items()) {
      if (!used_.contains(key)) {
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        BadMessage(PathOf(key), "unknown key (expected one of: " + known + ")");
      }
    }
  }

 private:
  int CheckInt(const json& v, const std::string& path, int lo, int hi) const {
    const std::string expected =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number_integer()) Bad(path, v, expected);
    const int64_t x = v.get<int64_t>();
    if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi)) {
      Bad(path, v, expected);
    }
    if (x < lo || x > hi) Bad(path, v, expected);
    return static_cast<int>(x);
  }
  double CheckNumber(const json& v, const std::string& path, double lo, double hi,
                     bool lo_open) const {
    std::ostringstream expected;
    expected << "a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
    if (!v.is_number()) Bad(path, v, expected.str());
    const double x = v.get<double>();
    if (!std::isfinite(x) || (lo_open ? x <= lo : x < lo) || x > hi) Bad(path, v, expected.str());
    return x;
  }
  template <typename T>
  void CheckDistinct(const std::string& key, const std::vector<T>& values) const {
    const std::set<T> unique(values.begin(), values.end());
    if (unique.size() != values.size()) BadMessage(PathOf(key), "values must be distinct");
  }

  const json* value_;
  std::string path_;
  const std::string* source_;
  std::set<std::string> used_;
};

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
    f.Number("train", 0, 1, true, &split->train);
    f.Number("validation", 0, 1, true, &split->validation);
    f.Number("test", 0, 1, true, &split->test);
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
  json root;
  try {
    root = ParseJsonRejectingDuplicates(text, source);
  } catch (const json::parse_error& e) {
    Fail(source, ": not valid JSON: ", e.what());
  }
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
    Fields f = top.Object("dataset");
    f.Int("throws", 1, 100000, &c.dataset.throws);
    f.Seed("seed", &c.dataset.seed);
    f.Bool("flips", &c.dataset.flips);
    f.Int("threads", 1, 256, &c.dataset.threads);
    f.Finish();
  }
  ParseSplit(top.Object("split"), c.dataset, &c.split);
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
  {
    Fields f = top.Object("windows");
    f.Int("w_in", 2, 1000, &c.windows.w_in);
    f.Int("w_out", 1, 1000, &c.windows.w_out);
    f.Ints("w_out_sweep", 1, 1000, &c.windows.w_out_sweep);
    f.Ints("w_in_sweep", 2, 1000, &c.windows.w_in_sweep);
    f.Number("sweep_d_px", 0, 1000, true, &c.windows.sweep_d_px);
    f.Finish();
  }
  {
    Fields f = top.Object("sampling");
    f.Numbers("spatial_d_px", 0, 1000, true, &c.sampling.spatial_d_px);
    f.Numbers("fixed_f_ms", 0, 10000, true, &c.sampling.fixed_f_ms);
    f.Number("input_window_ms", 0, 100000, true, &c.sampling.input_window_ms);
    f.Number("output_window_ms", 0, 100000, true, &c.sampling.output_window_ms);
    f.String("spatial_mode", {"crossing", "first-past"}, &c.sampling.spatial_mode);
    f.Finish();
  }
  {
    Fields f = top.Object("training");
    f.Int("epochs", 1, 100000, &c.training.epochs);
    f.Int("batch", 1, 1 << 20, &c.training.batch);
    f.Number("learning_rate", 0, 10, true, &c.training.learning_rate);
    f.Int("hidden", 1, 4096, &c.training.hidden);
    f.String("decoder", {"repeat", "ar", "zeros"}, &c.training.decoder);
    f.Seed("seed", &c.training.seed);
    if (const json* v = f.Get("seeds")) {
      if (!v->is_array() || v->empty()) f.Bad(f.PathOf("seeds"), *v, "a non-empty array of seeds");
      for (size_t i = 0; i < v->size(); ++i) {
        if (!(*v)[i].is_number_unsigned())
          f.Bad(f.PathOf("seeds") + "/" + std::to_string(i), (*v)[i],
                "a non-negative integer seed");
        c.training.seeds.push_back((*v)[i].get<uint64_t>());
      }
      const std::set<uint64_t> unique(c.training.seeds.begin(), c.training.seeds.end());
      if (unique.size() != c.training.seeds.size())
        f.BadMessage(f.PathOf("seeds"), "values must be distinct");
    }
    f.Int("threads", 1, 256, &c.training.threads);
    f.Finish();
  }
  {
    Fields f = top.Object("baselines");
    f.Bool("enabled", &c.baselines.enabled);
    f.Number("restitution", 0, 1, false, &c.baselines.restitution);
    f.Finish();
  }
  {
    Fields f = top.Object("recorded");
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
    f.Int("folds", 2, 70, &c.recorded.folds);
    f.Number("validation_fraction", 0, 0.5, false, &c.recorded.validation_fraction);
    c.recorded.path = Resolve(base_dir, c.recorded.path_text);
    const bool exists = fs::is_directory(c.recorded.path);
    if (c.recorded.mode == "on" && !exists) {
      f.BadMessage(f.PathOf("path"), "recorded trajectories required but " +
                                         c.recorded.path.string() + " is not a directory");
    }
    c.recorded.enabled = c.recorded.mode == "on" || (c.recorded.mode == "auto" && exists);
    f.Finish();
  }
  {
    Fields f = top.Object("statistics");
    f.Int("resamples", 100, 1000000, &c.statistics.resamples);
    f.Number("level", 0.5, 0.999, false, &c.statistics.level);
    f.Seed("seed", &c.statistics.seed);
    f.Number("alpha", 0, 0.5, true, &c.statistics.alpha);
    f.Finish();
  }
  {
    Fields f = top.Object("endpoint");
    f.Bool("enabled", &c.endpoint.enabled);
    f.Int("w_in", 1, 10000, &c.endpoint.w_in);
    f.Int("hidden", 1, 4096, &c.endpoint.hidden);
    f.Int("epochs", 0, 100000, &c.endpoint.epochs);
    f.Number("compare_fixed_f_ms", 0, 1000, true, &c.endpoint.compare_fixed_f_ms);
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

json BenchConfig::ToJson() const {
  json split_json = {
      {"train", split.train}, {"validation", split.validation}, {"test", split.test}};
  if (!split.fractions) {
    split_json = {{"train", static_cast<int>(split.train)},
                  {"validation", static_cast<int>(split.validation)},
                  {"test", static_cast<int>(split.test)}};
  }
  return {
      {"name", name},
      {"scene", scene_text},
      {"dataset",
       {{"throws", dataset.throws},
        {"seed", dataset.seed},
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
        {"sweep_d_px", windows.sweep_d_px}}},
      {"sampling",
       {{"spatial_d_px", sampling.spatial_d_px},
        {"fixed_f_ms", sampling.fixed_f_ms},
        {"input_window_ms", sampling.input_window_ms},
        {"output_window_ms", sampling.output_window_ms},
        {"spatial_mode", sampling.spatial_mode}}},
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
        {"validation_fraction", recorded.validation_fraction}}},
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
}

}  // namespace evtraj::study
