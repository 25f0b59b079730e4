// `evtraj score`: an exported set read back, a submission checked against it, and the study's
// scorer (score.h) and paired comparisons (aggregate.h) run on them.

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>

#include "aggregate.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/core/util/npz.h"
#include "evtraj/study/open_bench.h"
#include "evtraj/study/score.h"
#include "open_bench_files.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const char* kOriginalUnits = "px,px,ms";
const char* kNormalizedUnits = "normalized";

// Splits one CSV line (no quoting: every field here is a number or a plain name).
std::vector<std::string_view> SplitCsv(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// The lines of a text file, without their line ends; a final empty line is dropped.
std::vector<std::string_view> Lines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

template <typename T>
T ParseField(std::string_view field, const std::string& source, size_t line,
             const std::string& column) {
  T v{};
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, v);
  EVTRAJ_CHECK(ec == std::errc() && ptr == end && !field.empty(), source, ":", line, ": column ",
               column, ": '", field, "' is not ",
               std::is_integral_v<T> ? "an integer" : "a number");
  return v;
}

// The exported set `name` in CSV form (export.cc SetCsv).
void ParseSetCsv(const std::string& text, const std::string& source, ExportedSet* s) {
  WindowSet& w = s->windows;
  const std::vector<std::string_view> lines = Lines(text);
  const size_t columns = 6 + 3 * static_cast<size_t>(w.w_in + w.w_out);
  EVTRAJ_CHECK(!lines.empty() && SplitCsv(lines[0]).size() == columns, source, ":1: header of ",
               lines.empty() ? 0 : SplitCsv(lines[0]).size(), " columns, expected ", columns,
               " (w_in ", w.w_in, ", w_out ", w.w_out, ")");
  for (size_t l = 1; l < lines.size(); ++l) {
    const std::vector<std::string_view> f = SplitCsv(lines[l]);
    EVTRAJ_CHECK(f.size() == columns, source, ":", l + 1, ": ", f.size(), " columns, expected ",
                 columns);
    s->ids.push_back(ParseField<int64_t>(f[0], source, l + 1, "window_id"));
    w.trajectory.push_back(ParseField<int32_t>(f[1], source, l + 1, "trajectory"));
    s->sample_index.push_back(ParseField<int64_t>(f[4], source, l + 1, "sample_index"));
    w.t_now_us.push_back(ParseField<int64_t>(f[5], source, l + 1, "t_now_us"));
    for (int k = 0; k < 3 * w.w_in; ++k)
      w.inputs.push_back(ParseField<double>(f[6 + k], source, l + 1, "input"));
    for (int k = 0; k < 3 * w.w_out; ++k)
      w.targets.push_back(ParseField<double>(f[6 + 3 * w.w_in + k], source, l + 1, "target"));
  }
}

// The set (if any) whose ids hold `id`.
std::string SetOfId(const json& dataset, int64_t id) {
  for (const auto& [name, s] : dataset["sets"].items()) {
    const int64_t first = s["first_id"].get<int64_t>();
    if (id >= first && id < first + s["windows"].get<int64_t>()) return name;
  }
  return "";
}

// Submission rows -> predictions in the set's window order, every check on the way.
std::vector<double> Arrange(const std::vector<int64_t>& ids, std::vector<double> values,
                            const std::string& units, const ExportedSet& set, const json& dataset,
                            const std::string& source) {
  const WindowSet& w = set.windows;
  const size_t per = static_cast<size_t>(w.w_out) * 3;
  EVTRAJ_CHECK(values.size() == ids.size() * per, source, ": ", values.size(),
               " predicted values for ", ids.size(), " window ids, expected ", per,
               " per window (w_out ", w.w_out, " x 3)");
  EVTRAJ_CHECK(units == kOriginalUnits || units == kNormalizedUnits, source, ": units '", units,
               "', expected '", kOriginalUnits,
               "' (x px, y px, time of arrival ms: original "
               "units) or '",
               kNormalizedUnits,
               "' (target channels normalised with the set's training normalisation)");
  const char* channel[] = {"x", "y", "toa"};
  for (size_t r = 0; r < ids.size(); ++r) {
    for (size_t k = 0; k < per; ++k) {
      EVTRAJ_CHECK(std::isfinite(values[r * per + k]), source, ": window id ", ids[r], ", point ",
                   k / 3 + 1, ", ", channel[k % 3], ": ", values[r * per + k],
                   " is not a finite number");
    }
  }
  const int64_t first = set.ids.empty() ? 0 : set.ids.front();
  const int64_t n = static_cast<int64_t>(w.size());
  std::vector<int64_t> row_of(w.size(), -1);
  for (size_t r = 0; r < ids.size(); ++r) {
    const int64_t id = ids[r];
    if (id < first || id >= first + n) {
      const std::string other = SetOfId(dataset, id);
      Fail(source, ": extra window id ", id, " (row ", r + 1, "): not in set '", set.name,
           "' (ids ", first, "..", first + n - 1, ")",
           other.empty() ? std::string(", nor in any set of the export")
                         : ", it is a window of set '" + other + "'");
    }
    int64_t& slot = row_of[static_cast<size_t>(id - first)];
    EVTRAJ_CHECK(slot < 0, source, ": window id ", id, " appears twice (rows ", slot + 1, " and ",
                 r + 1, ")");
    slot = static_cast<int64_t>(r);
  }
  std::string missing;
  size_t missing_count = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if (row_of[i] >= 0) continue;
    if (++missing_count <= 5) missing += (missing.empty() ? "" : ", ") + std::to_string(set.ids[i]);
  }
  EVTRAJ_CHECK(missing_count == 0, source, ": ", missing_count, " of the ", w.size(),
               " windows of set '", set.name, "' have no prediction (missing window ids ", missing,
               missing_count > 5 ? ", ..." : "", ")");
  std::vector<double> out(w.size() * per);
  for (size_t i = 0; i < w.size(); ++i)
    std::copy_n(values.begin() + row_of[i] * static_cast<int64_t>(per), per,
                out.begin() + static_cast<int64_t>(i * per));
  if (units == kNormalizedUnits) DenormalizePredictions(out, w.normalization);
  return out;
}

void ReadSubmissionNpz(const fs::path& path, const ExportedSet& set, std::vector<int64_t>* ids,
                       std::vector<double>* values, std::string* units) {
  const std::string source = path.string();
  const NpzMembers m = ReadNpz(path);
  const NpyArray& id = NpzMember(m, "window_id", source);
  const NpyArray& p = NpzMember(m, "predictions", source);
  EVTRAJ_CHECK(id.shape.size() == 1, source, ": window_id has ", id.shape.size(),
               " dimensions, expected 1 ([n])");
  *ids = id.ToInt64s(source + ": window_id");
  auto shape = [](const std::vector<int64_t>& s) {
    std::string t = "(";
    for (size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
    return t + ")";
  };
  EVTRAJ_CHECK(p.shape.size() == 3 && p.shape[0] == id.shape[0] &&
                   p.shape[1] == set.windows.w_out && p.shape[2] == 3,
               source, ": predictions has shape ", shape(p.shape), ", expected (", id.shape[0],
               ", ", set.windows.w_out, ", 3) = (window ids, w_out of set '", set.name,
               "', x/y/toa)");
  *values = p.ToDoubles(source + ": predictions");
  bool has_units = false;
  for (const auto& [name, a] : m) has_units |= name == "units";
  EVTRAJ_CHECK(has_units, source, ": no member 'units': add units='", kOriginalUnits,
               "' (original units) or units='", kNormalizedUnits, "' to numpy.savez");
  *units = NpzMember(m, "units", source).ToText(source + ": units");
}

void ReadSubmissionCsv(const fs::path& path, const ExportedSet& set, std::vector<int64_t>* ids,
                       std::vector<double>* values, std::string* units) {
  const std::string source = path.string();
  const std::string text = ReadFile(path);
  const std::vector<std::string_view> lines = Lines(text);
  EVTRAJ_CHECK(!lines.empty(), source,
               ": empty file, expected a header window_id,k,x_px,y_px,toa_ms");
  if (lines[0] == "window_id,k,x_px,y_px,toa_ms") {
    *units = kOriginalUnits;
  } else if (lines[0] == "window_id,k,x_norm,y_norm,toa_norm") {
    *units = kNormalizedUnits;
  } else {
    Fail(source, ":1: header '", lines[0],
         "', expected window_id,k,x_px,y_px,toa_ms (original units) or "
         "window_id,k,x_norm,y_norm,toa_norm (normalised)");
  }
  const int64_t w_out = set.windows.w_out;
  std::map<int64_t, size_t> row;  // window id -> its row in ids
  std::vector<std::vector<char>> seen;
  for (size_t l = 1; l < lines.size(); ++l) {
    const std::vector<std::string_view> f = SplitCsv(lines[l]);
    EVTRAJ_CHECK(f.size() == 5, source, ":", l + 1, ": ", f.size(), " columns, expected 5");
    const int64_t id = ParseField<int64_t>(f[0], source, l + 1, "window_id");
    const int64_t k = ParseField<int64_t>(f[1], source, l + 1, "k");
    EVTRAJ_CHECK(k >= 1 && k <= w_out, source, ":", l + 1, ": k = ", k, ", expected 1..", w_out,
                 " (the predicted point; w_out of set '", set.name, "')");
    auto [it, fresh] = row.emplace(id, ids->size());
    if (fresh) {
      ids->push_back(id);
      values->resize(values->size() + static_cast<size_t>(w_out) * 3, NAN);
      seen.emplace_back(static_cast<size_t>(w_out), 0);
    }
    char& s = seen[it->second][static_cast<size_t>(k - 1)];
    EVTRAJ_CHECK(!s, source, ":", l + 1, ": window id ", id, " point k = ", k, " given twice");
    s = 1;
    double* v = values->data() + (it->second * static_cast<size_t>(w_out) + (k - 1)) * 3;
    for (int c = 0; c < 3; ++c) v[c] = ParseField<double>(f[2 + c], source, l + 1, "value");
  }
  for (size_t r = 0; r < ids->size(); ++r) {
    for (int64_t k = 0; k < w_out; ++k)
      EVTRAJ_CHECK(seen[r][static_cast<size_t>(k)], source, ": window id ", (*ids)[r],
                   " has no row for point k = ", k + 1, " (expected k = 1..", w_out, ")");
  }
}

// A submission file read and arranged in the set's window order (`dataset` names the set a
// stray window id belongs to).
std::vector<double> ReadArranged(const fs::path& path, const ExportedSet& set,
                                 const json& dataset) {
  std::vector<int64_t> ids;
  std::vector<double> values;
  std::string units;
  const std::string ext = path.extension().string();
  if (ext == ".npz") {
    ReadSubmissionNpz(path, set, &ids, &values, &units);
  } else if (ext == ".csv") {
    ReadSubmissionCsv(path, set, &ids, &values, &units);
  } else {
    Fail(path.string(), ": predictions must be an .npz or a .csv file (got '", ext, "')");
  }
  return Arrange(ids, std::move(values), units, set, dataset, path.string());
}

std::string Fmt(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// "5.03 [4.60, 5.51]" from an interval of stats.
std::string WithCi(const json& interval) {
  if (!interval.contains("value")) return "–";
  return Fmt(interval["value"].get<double>()) + " [" + Fmt(interval["ci_low"].get<double>()) +
         ", " + Fmt(interval["ci_high"].get<double>()) + "]";
}

}  // namespace

json ReadDatasetJson(const fs::path& dir) {
  const fs::path path = dir / kDatasetFile;
  EVTRAJ_CHECK(fs::exists(path), dir.string(), ": no ", kDatasetFile,
               ": not an export of `evtraj export`, or an incomplete one");
  json d;
  try {
    d = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    Fail(path.string(), ": not valid JSON: ", e.what());
  }
  EVTRAJ_CHECK(d.value("format", 0) == kExportFormat, path.string(), ": /format ",
               d.value("format", 0), ", expected ", kExportFormat);
  return d;
}

BenchConfig ScoringConfig(const json& dataset) {
  BenchConfig c;
  const json& s = dataset.at("config").at("statistics");
  c.statistics.resamples = s.at("resamples").get<int>();
  c.statistics.level = s.at("level").get<double>();
  c.statistics.seed = s.at("seed").get<uint64_t>();
  c.statistics.alpha = s.at("alpha").get<double>();
  return c;
}

std::string ReadExportFile(const fs::path& dir, const json& dataset, const std::string& name) {
  const fs::path path = dir / name;
  EVTRAJ_CHECK(dataset["files"].contains(name), dir.string(), "/", kDatasetFile,
               ": /files lists no '", name, "'");
  const std::string bytes = ReadFile(path);
  const json& f = dataset["files"][name];
  EVTRAJ_CHECK(bytes.size() == f["bytes"].get<size_t>() &&
                   ContentHash(bytes) == f["fnv1a64"].get<std::string>(),
               path.string(), ": ", bytes.size(), " bytes of hash ", ContentHash(bytes),
               ", dataset.json says ", f["bytes"].get<size_t>(), " bytes of hash ",
               f["fnv1a64"].get<std::string>(), ": the file changed since the export");
  return bytes;
}

const json& SetEntry(const json& dataset, const std::string& name, const fs::path& dir) {
  if (!dataset["sets"].contains(name)) {
    std::string list;
    for (const auto& [n, s] : dataset["sets"].items()) list += (list.empty() ? "" : ", ") + n;
    Fail(dir.string(), ": the export has no set '", name, "'; its sets: ", list);
  }
  return dataset["sets"][name];
}

ExportedSet LoadExportedSet(const fs::path& dir, const std::string& name) {
  const json d = ReadDatasetJson(dir);
  const json& e = SetEntry(d, name, dir);
  ExportedSet s;
  s.name = name;
  s.windows.w_in = e["w_in"].get<int>();
  s.windows.w_out = e["w_out"].get<int>();
  s.windows.normalization =
      NormalizationFromJson(e["normalization"], (dir / kDatasetFile).string());
  const std::string file = e["file"].get<std::string>();
  const std::string bytes = ReadExportFile(dir, d, file);
  const std::string source = (dir / file).string();
  if (file.size() > 4 && file.compare(file.size() - 4, 4, ".npz") == 0) {
    const NpzMembers m = DecodeNpz(bytes, source);
    s.ids = NpzMember(m, "window_id", source).ToInt64s(source + ": window_id");
    s.windows.inputs = NpzMember(m, "inputs", source).ToDoubles(source + ": inputs");
    s.windows.targets = NpzMember(m, "targets", source).ToDoubles(source + ": targets");
    for (int64_t t : NpzMember(m, "trajectory", source).ToInt64s(source + ": trajectory"))
      s.windows.trajectory.push_back(static_cast<int32_t>(t));
    s.windows.t_now_us = NpzMember(m, "t_now_us", source).ToInt64s(source + ": t_now_us");
    s.sample_index = NpzMember(m, "sample_index", source).ToInt64s(source + ": sample_index");
  } else {
    ParseSetCsv(bytes, source, &s);
  }
  const size_t n = e["windows"].get<size_t>();
  EVTRAJ_CHECK(s.ids.size() == n && s.windows.size() == n && s.sample_index.size() == n &&
                   s.windows.inputs.size() == n * 3 * s.windows.w_in &&
                   s.windows.targets.size() == n * 3 * s.windows.w_out,
               source, ": ", s.ids.size(), " windows, dataset.json says ", n);
  for (size_t i = 0; i < n; ++i) {
    EVTRAJ_CHECK(s.ids[i] == e["first_id"].get<int64_t>() + static_cast<int64_t>(i), source,
                 ": window ", i, " has id ", s.ids[i], ", expected consecutive ids");
  }
  return s;
}

std::vector<double> ReadSubmission(const fs::path& path, const ExportedSet& set) {
  return ReadArranged(path, set, {{"sets", json::object()}});
}

void WriteSubmission(const fs::path& path, const ExportedSet& set,
                     const std::vector<double>& predictions) {
  const WindowSet& w = set.windows;
  const size_t per = static_cast<size_t>(w.w_out) * 3;
  EVTRAJ_CHECK(predictions.size() == w.size() * per, "WriteSubmission: ", predictions.size(),
               " values for ", w.size(), " windows of ", per);
  const std::string ext = path.extension().string();
  if (ext == ".npz") {
    const int64_t n = static_cast<int64_t>(w.size());
    WriteNpz(path, {{"window_id", NpyArray::Int64({n}, set.ids)},
                    {"predictions", NpyArray::Float64({n, w.w_out, 3}, predictions)},
                    {"units", NpyArray::String(kOriginalUnits)}});
  } else if (ext == ".csv") {
    std::string csv = "window_id,k,x_px,y_px,toa_ms\n";
    char buf[128];
    for (size_t i = 0; i < w.size(); ++i) {
      for (int k = 0; k < w.w_out; ++k) {
        const double* p = predictions.data() + i * per + 3 * static_cast<size_t>(k);
        std::snprintf(buf, sizeof buf, "%lld,%d,%.17g,%.17g,%.17g\n",
                      static_cast<long long>(set.ids[i]), k + 1, p[0], p[1], p[2]);
        csv += buf;
      }
    }
    WriteFileAtomic(path, csv);
  } else {
    Fail(path.string(), ": predictions are written as .npz or .csv (got '", ext, "')");
  }
}

json ScoreAgainstReferences(const fs::path& dir, const json& dataset, const std::string& set_name,
                            const std::string& name, json score) {
  const BenchConfig c = ScoringConfig(dataset);
  json out = {{"set", set_name},
              {"predictor", name},
              {"run", dataset["run"]["label"]},
              {"study", dataset["study"]},
              {"windows", score["windows"]},
              {"score", score},
              {"reference", json::object()},
              {"comparisons", json::array()}};
  if (!dataset["files"].contains(kReferenceFile)) return out;
  const json ref = json::parse(ReadExportFile(dir, dataset, kReferenceFile));
  if (!ref.contains(set_name)) return out;
  for (const auto& [ref_name, ref_score] : ref[set_name].items()) {
    out["reference"][ref_name] = ref_score;
    if (ref_name.rfind("lstm_seed", 0) == 0) continue;
    out["comparisons"].push_back(
        Compare(set_name + ": " + name + " vs " + ref_name, name, score, ref_name, ref_score, c));
  }
  return out;
}

json ScoreSubmission(const fs::path& dir, const std::string& set_name,
                     const fs::path& predictions_path, const std::string& name) {
  const json dataset = ReadDatasetJson(dir);
  const ExportedSet set = LoadExportedSet(dir, set_name);
  const std::vector<double> predictions = ReadArranged(predictions_path, set, dataset);
  json score = ScoreJson(ScoringConfig(dataset), set.windows, predictions);
  return ScoreAgainstReferences(dir, dataset, set_name, name, std::move(score));
}

std::string ScoreMarkdown(const json& s) {
  std::string md = "## " + s["predictor"].get<std::string>() + " on " +
                   s["study"].get<std::string>() + " / " + s["run"].get<std::string>() + " / " +
                   s["set"].get<std::string>() + " (" +
                   std::to_string(s["windows"].get<int64_t>()) + " windows)\n\n";
  md +=
      "| predictor | spatial RMSE px [95% CI] | temporal RMSE ms [95% CI] | free flight px | "
      "bounce ahead px | bounce in input px |\n|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, const json& score) {
    const json& st = score["stats"];
    std::string r = "| " + name + " | " + WithCi(st["spatial_rmse_px"]) + " | " +
                    WithCi(st["temporal_rmse_ms"]) + " |";
    for (const char* type : {"free_flight", "bounce_ahead", "bounce_in_input"}) {
      const json& t = st["by_window_type"][type];
      r += " " + (t.value("windows", 0) > 0 ? WithCi(t["spatial_rmse_px"]) : std::string("–")) +
           " |";
    }
    return r + "\n";
  };
  md += row("**" + s["predictor"].get<std::string>() + "**", s["score"]);
  for (const auto& [name, score] : s["reference"].items()) {
    // the LSTM over seeds: its mean and the pooled interval; the per-window-type errors are
    // its first seed's (results.json keeps those)
    if (score.contains("pooled") && score.contains("over")) {
      json shown = score;
      for (const char* metric : {"spatial", "temporal"}) {
        const std::string key = std::string(metric) + (metric[0] == 's' ? "_rmse_px" : "_rmse_ms");
        shown["stats"][key] = score["pooled"][metric];
        shown["stats"][key]["value"] = score[key];
      }
      md += row(name + " (mean of " + std::to_string(score["evaluations"].get<int>()) +
                    " seeds, pooled CI)",
                shown);
    } else {
      md += row(name, score);
    }
  }
  if (s.contains("latency_us")) {
    const json& l = s["latency_us"];
    md += "\nLatency per query (" + std::to_string(l["count"].get<int64_t>()) +
          " queries, µs): median " + Fmt(l["median"].get<double>(), 1) + ", p90 " +
          Fmt(l["p90"].get<double>(), 1) + ", p99 " + Fmt(l["p99"].get<double>(), 1) + ", max " +
          Fmt(l["max"].get<double>(), 1) + ", mean " + Fmt(l["mean"].get<double>(), 1) + "\n";
  }
  if (!s["comparisons"].empty()) {
    md +=
        "\n| claim | throws | pooled RMSE difference px [95% CI] | Wilcoxon p | verdict "
        "|\n|---|---|---|---|---|\n";
    for (const json& c : s["comparisons"]) {
      std::string diff = "–", p = "–";
      if (c.contains("comparison")) {
        diff = WithCi(c["comparison"]["difference"]);
        p = Fmt(c["comparison"]["wilcoxon"]["p"].get<double>(), 4);
      }
      md += "| " + c["claim"].get<std::string>() + " | " + std::to_string(c["throws"].get<int>()) +
            " | " + diff + " | " + p + " | " + c["verdict"].get<std::string>() + " |\n";
    }
  }
  return md;
}

}  // namespace evtraj::study
