// `evtraj export`: a run's windows exactly as the study builds them (SampleAndWindow), written
// for predictors outside evtraj, with the reference scores the study computed on them.

#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "aggregate.h"
#include "evtraj/core/learn/stats.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/core/util/npz.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/study/code_hash.h"
#include "evtraj/study/open_bench.h"
#include "open_bench_files.h"
#include "stages.h"
#include "tracker_bias_apply.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// One set to export: its windows and, for the evaluation sets, the trajectories they come from.
struct SetToWrite {
  std::string name;
  const WindowSet* windows;
  // Per throw (trajectory id / 2; a flip has its throw's stretch sizes): the stretches its
  // windows were made from (RunWindows::sampled_stretches or recorded_stretches).
  const std::vector<std::vector<Track>>* stretches;
  // trajectory id -> its samples (test and recorded only: what the online replay sends).
  std::map<int32_t, Track> samples;
};

// Each window's sample index in its (joined) trajectory: MakeWindows makes, stretch by stretch,
// one window per sample with w_in samples before it and w_out after it in the same stretch.
// The index is checked against the samples' times when they are known.
std::vector<int64_t> SampleIndices(const SetToWrite& s) {
  const WindowSet& w = *s.windows;
  std::map<int32_t, std::vector<int64_t>> ends;
  for (int32_t id : w.trajectory) {
    if (ends.count(id)) continue;
    std::vector<int64_t>& e = ends[id];
    int64_t offset = 0;
    for (const Track& stretch : s.stretches->at(static_cast<size_t>(id / 2))) {
      const auto n = static_cast<int64_t>(stretch.size());
      for (int64_t i = w.w_in; i + w.w_out < n; ++i) e.push_back(offset + i);
      offset += n;
    }
  }
  std::vector<int64_t> index(w.size());
  std::map<int32_t, size_t> seen;
  for (size_t i = 0; i < w.size(); ++i) {
    const size_t k = seen[w.trajectory[i]]++;
    const std::vector<int64_t>& e = ends[w.trajectory[i]];
    EVTRAJ_CHECK(k < e.size(), "export: trajectory ", w.trajectory[i], " of set ", s.name, " has ",
                 k + 1, "+ windows, its stretches give ", e.size(),
                 " (internal inconsistency between samples and windows)");
    index[i] = e[k];
    auto it = s.samples.find(w.trajectory[i]);
    if (it != s.samples.end()) {
      EVTRAJ_CHECK(index[i] < static_cast<int64_t>(it->second.size()) &&
                       it->second[static_cast<size_t>(index[i])].t_us == w.t_now_us[i],
                   "export: window ", i, " of set ", s.name,
                   " does not end at its trajectory's sample ", index[i],
                   " (internal inconsistency between samples and windows)");
    }
  }
  return index;
}

std::string SetCsv(const WindowSet& w, const std::vector<int64_t>& ids,
                   const std::vector<int32_t>& throws, const std::vector<WindowType>& types,
                   const std::vector<int64_t>& sample_index) {
  std::ostringstream out;
  out.precision(17);
  out << "window_id,trajectory,throw,window_type,sample_index,t_now_us";
  for (int k = 1; k <= w.w_in; ++k)
    out << ",in" << k << "_x_px,in" << k << "_y_px,in" << k << "_dt_ms";
  for (int k = 1; k <= w.w_out; ++k)
    out << ",out" << k << "_x_px,out" << k << "_y_px,out" << k << "_toa_ms";
  out << '\n';
  for (size_t i = 0; i < w.size(); ++i) {
    out << ids[i] << ',' << w.trajectory[i] << ',' << throws[i] << ',' << static_cast<int>(types[i])
        << ',' << sample_index[i] << ',' << w.t_now_us[i];
    for (int k = 0; k < w.w_in * 3; ++k) out << ',' << w.input(i)[k];
    for (int k = 0; k < w.w_out * 3; ++k) out << ',' << w.target(i)[k];
    out << '\n';
  }
  return out.str();
}

std::string SamplesCsv(const std::map<int32_t, Track>& samples) {
  std::ostringstream out;
  out.precision(17);
  out << "trajectory,sample,t_us,u_px,v_px\n";
  for (const auto& [id, track] : samples) {
    for (size_t i = 0; i < track.size(); ++i)
      out << id << ',' << i << ',' << track[i].t_us << ',' << track[i].u_px << ',' << track[i].v_px
          << '\n';
  }
  return out.str();
}

// The reference predictors of the study on a run's test and recorded sets: the LSTM of every
// training seed (combined over seeds exactly as results.json does) and the baselines. Copies
// each seed's model to <out>/models/lstm_seed<S>.
json ReferenceScores(const StageContext& context, const StageOutput& tracked,
                     const std::string& recorded_hash, const RunWindows& w, const fs::path& out,
                     json* models) {
  const BenchConfig& c = *context.config;
  json ref = json::object();
  std::map<std::string, std::vector<json>> lstm;
  for (uint64_t seed : c.training.AllSeeds()) {
    const StageOutput t = TrainStage(context, tracked, recorded_hash, w, seed);
    const std::string name = "lstm_seed" + std::to_string(seed);
    for (const char* set : {"test", "recorded"}) {
      if (!t.summary.contains(set) || !t.summary[set].contains("lstm")) continue;
      ref[set][name] = t.summary[set]["lstm"];
      lstm[set].push_back(t.summary[set]["lstm"]);
    }
    const fs::path dest = out / "models" / name;
    fs::remove_all(dest);
    fs::create_directories(dest);
    fs::copy(t.dir / "model", dest, fs::copy_options::recursive);
    (*models)[name] = {{"path", "models/" + name}, {"seed", seed}, {"stage", t.key.hash}};
  }
  for (auto& [set, scores] : lstm) ref[set]["lstm"] = CombineScores(scores, c);
  if (c.baselines.enabled) {
    const StageOutput b = BaselineStage(context, tracked, recorded_hash, w);
    for (const char* set : {"test", "recorded"}) {
      if (!b.summary.contains(set)) continue;
      for (const auto& [predictor, score] : b.summary[set].items()) ref[set][predictor] = score;
    }
    ref["baselines_fitted"] = b.summary["fitted"];
  }
  return ref;
}

}  // namespace

json ExportRun(const BenchConfig& config_in, const ExportOptions& options) {
  EVTRAJ_CHECK(options.format == "npz" || options.format == "csv", "export: format '",
               options.format, "', expected npz or csv");
  EVTRAJ_CHECK(!options.out_dir.empty(), "export: no output folder");
  const fs::path out = options.out_dir;
  if (fs::exists(out)) {
    EVTRAJ_CHECK(fs::is_directory(out), out.string(), ": exists and is not a folder");
    EVTRAJ_CHECK(fs::is_empty(out) || fs::exists(out / kDatasetFile), out.string(),
                 ": not empty and holds no export (", kDatasetFile,
                 "); give an empty or new folder");
    // the old export is incomplete from here on: dataset.json, written last, marks a whole one;
    // its files go too, so none of them outlives it unlisted
    if (fs::exists(out / kDatasetFile)) {
      json old;
      try {
        old = json::parse(ReadFile(out / kDatasetFile));
      } catch (const json::exception&) {
        // unreadable: only dataset.json itself is known to be ours
      }
      fs::remove(out / kDatasetFile);
      if (old.is_object() && old.contains("files") && old["files"].is_object()) {
        for (const auto& [name, f] : old["files"].items()) {
          // names of our own making only: no path that leaves the folder
          if (name.find("..") == std::string::npos && !name.empty() && name[0] != '/')
            fs::remove(out / name);
        }
      }
      fs::remove_all(out / "models");
    }
  }
  fs::create_directories(out);

  const BenchConfig config = WithThreads(config_in, options.threads);
  StageCache cache(options.cache_dir);
  const StageContext context{&config, &cache, options.program_version, options.quiet, 0};
  const StageOutput simulated = SimulateStage(context);
  StageOutput tracked = TrackStage(context, simulated);
  const std::vector<Track> tracks = TracksOf(LoadStudyTracks(config, &tracked));
  std::vector<Track> recorded;
  std::string recorded_hash = "none";
  if (config.recorded.enabled) {
    recorded = ReadRecordedTrajectories(config.recorded.path);
    recorded_hash = HashRecordedDir(config.recorded.path);
  }

  // the run, by label, as the study resolves it
  RunSpec spec;
  std::string figure;
  std::vector<std::string> labels;
  for (const RunSlot& slot : StudySlots(config)) {
    const RunSpec s = ResolveSlot(config, slot, tracks);
    labels.push_back(s.Label());
    if (figure.empty() &&
        (s.Label() == options.run || (options.run == "main" && slot.figure == "main"))) {
      spec = s;
      figure = slot.figure;
    }
  }
  if (figure.empty()) {
    std::string list;
    for (const std::string& l : labels) list += (list.empty() ? "" : ", ") + l;
    Fail("export: no run '", options.run, "' in study ", config.name, "; its runs: main, ", list);
  }
  const RunWindows w = SampleAndWindow(config, tracks, recorded, spec);
  const DatasetOptions dataset = SyntheticDataset(config, spec);

  const auto* synthetic = &w.sampled_stretches;
  std::vector<SetToWrite> sets = {{"train", &w.synthetic.train, synthetic, {}},
                                  {"validation", &w.synthetic.validation, synthetic, {}},
                                  {"test", &w.synthetic.test, synthetic, {}}};
  for (int32_t id : w.synthetic.test.trajectory) {
    if (sets[2].samples.count(id)) continue;
    const Track& t = w.sampled.at(static_cast<size_t>(id / 2));
    sets[2].samples[id] = id % 2 == 1 ? FlipX(t, dataset.width_px) : t;
  }
  json folds = json::array();
  if (!recorded.empty()) {
    sets.push_back({"recorded", &w.recorded_all, &w.recorded_stretches, {}});
    for (int32_t id : w.recorded_all.trajectory)
      sets.back().samples.emplace(id, w.recorded_sampled.at(static_cast<size_t>(id / 2)));
    for (size_t k = 0; k < w.recorded_folds.size(); ++k) {
      const Dataset& f = w.recorded_folds[k];
      folds.push_back({{"fold", k},
                       {"train", f.split.train},
                       {"validation", f.split.validation},
                       {"test", f.split.test}});
      const std::string prefix = "recorded_fold" + std::to_string(k) + "_";
      for (const auto& [part, set] :
           {std::pair{"train", &f.train}, {"validation", &f.validation}, {"test", &f.test}}) {
        if (set->size() > 0) sets.push_back({prefix + part, set, &w.recorded_stretches, {}});
      }
    }
  }

  json files = json::object();
  auto write = [&](const std::string& name, const std::string& bytes) {
    WriteFileAtomic(out / name, bytes);
    files[name] = {{"bytes", bytes.size()}, {"fnv1a64", ContentHash(bytes)}};
  };
  Progress progress("export " + spec.Label(), static_cast<int64_t>(sets.size()), "sets",
                    options.quiet);
  json sets_json = json::object();
  int64_t next_id = 0;
  for (const SetToWrite& s : sets) {
    const WindowSet& ws = *s.windows;
    std::vector<int64_t> ids(ws.size());
    for (size_t i = 0; i < ws.size(); ++i) ids[i] = next_id + static_cast<int64_t>(i);
    const std::vector<int32_t> throws = ThrowOfWindows(ws);
    const std::vector<WindowType> types = ClassifyWindows(ws);
    const std::vector<int64_t> sample_index = SampleIndices(s);
    const std::string file = s.name + "." + options.format;
    if (options.format == "npz") {
      const int64_t n = static_cast<int64_t>(ws.size());
      std::vector<uint8_t> type_codes;
      for (WindowType t : types) type_codes.push_back(static_cast<uint8_t>(t));
      write(file, EncodeNpz({{"window_id", NpyArray::Int64({n}, ids)},
                             {"inputs", NpyArray::Float64({n, ws.w_in, 3}, ws.inputs)},
                             {"targets", NpyArray::Float64({n, ws.w_out, 3}, ws.targets)},
                             {"trajectory", NpyArray::Int32({n}, ws.trajectory)},
                             {"throw", NpyArray::Int32({n}, throws)},
                             {"window_type", NpyArray::Uint8({n}, type_codes)},
                             {"sample_index", NpyArray::Int64({n}, sample_index)},
                             {"t_now_us", NpyArray::Int64({n}, ws.t_now_us)}}));
    } else {
      write(file, SetCsv(ws, ids, throws, types, sample_index));
    }
    std::set<int32_t> distinct(throws.begin(), throws.end());
    json entry = {{"file", file},
                  {"windows", ws.size()},
                  {"first_id", next_id},
                  {"throws", distinct.size()},
                  {"w_in", ws.w_in},
                  {"w_out", ws.w_out},
                  {"normalization", NormalizationToJson(ws.normalization)}};
    if (!s.samples.empty()) {
      entry["samples_file"] = s.name + "_samples.csv";
      write(s.name + "_samples.csv", SamplesCsv(s.samples));
    }
    sets_json[s.name] = entry;
    next_id += static_cast<int64_t>(ws.size());
    progress.Advance();
  }
  progress.Finish();

  json models = json::object();
  if (options.reference) {
    const json ref = ReferenceScores(context, tracked, recorded_hash, w, out, &models);
    write(kReferenceFile, ref.dump(1) + "\n");
    for (const auto& [name, m] : models.items()) {
      for (const auto& entry : fs::directory_iterator(out / m["path"].get<std::string>())) {
        const std::string bytes = ReadFile(entry.path());
        files[m["path"].get<std::string>() + "/" + entry.path().filename().string()] = {
            {"bytes", bytes.size()}, {"fnv1a64", ContentHash(bytes)}};
      }
    }
  }

  json d = {
      {"format", kExportFormat},
      {"study", config.name},
      {"config", config_in.ToJson()},
      {"run",
       {{"label", spec.Label()},
        {"figure", figure},
        {"strategy", spec.strategy},
        {"parameter", spec.parameter},
        {"w_in", spec.w_in},
        {"w_out", spec.w_out}}},
      {"seeds",
       {{"dataset", config.dataset.seed},
        {"split", config.training.seed},
        {"training", config.training.AllSeeds()},
        {"statistics", config.statistics.seed}}},
      {"split",
       {{"by", "throw (a throw and its x-flip share a part; trajectory id = 2 throw + flip)"},
        {"train", w.synthetic.split.train},
        {"validation", w.synthetic.split.validation},
        {"test", w.synthetic.split.test}}},
      {"recorded_folds", folds},
      {"units",
       {{"inputs", {"x px", "y px", "dt ms (since the previous sample)"}},
        {"targets", {"x px", "y px", "toa ms (time of arrival from the window's last sample)"}},
        {"normalization",
         "values are in original units; each set's normalization (training-split mean and "
         "std per channel, as our LSTM trains with) is given beside it"}}},
      {"window_types",
       {WindowTypeName(WindowType::kFreeFlight), WindowTypeName(WindowType::kBounceAhead),
        WindowTypeName(WindowType::kBounceInInput)}},
      {"sets", sets_json},
      {"models", models},
      {"stages", {{"simulate", simulated.key.hash}, {"track", tracked.key.hash}}},
      {"program", {{"version", ProgramVersion()}, {"commit", ProgramCommit()}}},
      {"hash", "fnv1a64: 64-bit FNV-1a of the file's bytes, 16 hex digits"},
      {"files", files}};
  WriteFileAtomic(out / kDatasetFile, d.dump(1) + "\n");
  return d;
}

}  // namespace evtraj::study
