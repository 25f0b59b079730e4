// SimulateDataset: a thread pool over this shard's trajectory indices, atomic files, resume and
// the manifest.
#include "evtraj/sim/dataset.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/parallel_for.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/simulator.h"
#include "json_fields.h"
#include "manifest_reader.h"

namespace evtraj::sim {

namespace {
namespace fs = std::filesystem;
using scene::detail::Fields;

constexpr const char* kManifestFormat = "evtraj-sim-manifest";
constexpr int kManifestVersion = 1;
// Trajectories simulated between two manifest writes: memory holds one block's figures.
constexpr int64_t kBlockTrajectories = 4096;

// Everything the manifest records besides the per-trajectory entries.
struct ManifestHeader {
  std::string scene_hash;
  std::string scene_name;
  uint64_t seed = 0;
  int64_t count = 0;
  int shard_index = 0;
  int shard_count = 1;
  int64_t step_us = 0;
  int substeps = 1;
};

// Lines of a trajectory file that ends in a newline (-1 if it is missing, empty or cut inside a
// line). A file under its final name was renamed there whole, but another tool may have cut it
// since: a kept file must have the header line plus its manifest entry's row count.
int64_t CountLines(const fs::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return -1;
  char buf[1 << 16];
  int64_t lines = 0;
  size_t got = 0;
  char last = 0;
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) {
    for (size_t i = 0; i < got; ++i) lines += buf[i] == '\n';
    last = buf[got - 1];
  }
  std::fclose(f);
  return last == '\n' ? lines : -1;
}

nlohmann::ordered_json InfoToJson(const TrajectoryInfo& t) {
  nlohmann::ordered_json j;
  j["index"] = t.index;
  j["file"] = t.file;
  j["seed"] = t.seed;
  j["redraws"] = t.redraws;
  j["bounces_in_view"] = t.bounces_in_view;
  j["duration_in_view_us"] = t.duration_in_view_us;
  j["mean_speed_pxps"] = t.mean_speed_pxps;
  j["rows"] = t.rows;
  return j;
}

TrajectoryInfo InfoFromJson(Fields f) {
  TrajectoryInfo t;
  t.index = f.Integer("index", 0, INT64_MAX, "trajectory index");
  t.file = f.String("file", "trajectory file name");
  t.seed = f.Unsigned("seed", "seed of the accepted throw");
  t.redraws = static_cast<int>(f.Integer("redraws", 0, INT32_MAX, "rejected throws"));
  for (int64_t b : f.IntegerArray("bounces_in_view", 0, INT32_MAX, "table bounces per ball"))
    t.bounces_in_view.push_back(static_cast<int>(b));
  t.duration_in_view_us = f.Integer("duration_in_view_us", 0, INT64_MAX, "microseconds");
  t.mean_speed_pxps = f.Number("mean_speed_pxps", scene::detail::AtLeast(0), "pixels/second");
  t.rows = f.Integer("rows", 0, INT64_MAX, "CSV data rows");
  f.Finish();
  return t;
}

void WriteManifest(const fs::path& path, const ManifestHeader& h,
                   const std::map<int64_t, TrajectoryInfo>& entries) {
  nlohmann::ordered_json j;
  j["format"] = kManifestFormat;
  j["format_version"] = kManifestVersion;
  j["program_version"] = EVTRAJ_VERSION;
  j["scene_name"] = h.scene_name;
  j["scene_hash"] = h.scene_hash;
  j["global_seed"] = h.seed;
  j["count"] = h.count;
  j["shard"] = {{"index", h.shard_index}, {"count", h.shard_count}};
  j["step_us"] = h.step_us;
  j["substeps"] = h.substeps;
  int64_t rejections = 0;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& [index, info] : entries) {
    rejections += info.redraws;
    list.push_back(InfoToJson(info));
  }
  int64_t listed = 0;
  for (int64_t i = 0; i < h.count; ++i) listed += entries.count(i);
  j["complete"] = listed == h.count;
  j["total_rejections"] = rejections;
  j["trajectories"] = std::move(list);
  WriteFileAtomic(path, j.dump(2) + "\n");
}

// The manifest of WriteManifest, streamed: header fields, then entries one at a time (in index
// order), then the totals, into a temporary file renamed onto `path` by Commit().
class ManifestStream {
 public:
  ManifestStream(const fs::path& path, const ManifestHeader& h) : h_(h), writer_(path, false) {
    nlohmann::ordered_json j;
    j["format"] = kManifestFormat;
    j["format_version"] = kManifestVersion;
    j["program_version"] = EVTRAJ_VERSION;
    j["scene_name"] = h.scene_name;
    j["scene_hash"] = h.scene_hash;
    j["global_seed"] = h.seed;
    j["count"] = h.count;
    j["shard"] = {{"index", h.shard_index}, {"count", h.shard_count}};
    j["step_us"] = h.step_us;
    j["substeps"] = h.substeps;
    std::string text = j.dump(2);
    text.resize(text.size() - 2);  // "\n}"
    writer_.stream() << text << ",\n  \"trajectories\": [";
  }

  void Add(const TrajectoryInfo& info) {
    std::string text = InfoToJson(info).dump(2);
    std::string indented;
    for (char c : text) {
      indented += c;
      if (c == '\n') indented += "    ";
    }
    writer_.stream() << (entries_ > 0 ? ",\n    " : "\n    ") << indented;
    ++entries_;
    rejections_ += info.redraws;
    // entries come in index order, each index once: those below the count are the listed ones
    if (info.index >= 0 && info.index < h_.count) ++listed_;
  }

  void Commit() {
    writer_.stream() << (entries_ > 0 ? "\n  ]" : "]")
                     << ",\n  \"complete\": " << (listed_ == h_.count ? "true" : "false")
                     << ",\n  \"total_rejections\": " << rejections_ << "\n}\n";
    writer_.Commit();
  }

 private:
  ManifestHeader h_;
  AtomicWriter writer_;
  int64_t entries_ = 0;
  int64_t listed_ = 0;
  int64_t rejections_ = 0;
};

// The entries of an existing manifest, one at a time in index order (ManifestReader), after
// refusing one from another scene or seed. Memory holds one entry, whatever the count.
class OldEntries {
 public:
  OldEntries(const fs::path& path, const ManifestHeader& h)
      : source_(path.string()),
        reader_(path, path.parent_path() / (".manifest.entries." + std::to_string(::getpid()))) {
    const nlohmann::json& root = reader_.header();
    EVTRAJ_CHECK(root.is_object() && root.value("format", "") == kManifestFormat, source_,
                 ": not an evtraj simulate manifest (expected \"format\": \"", kManifestFormat,
                 "\")");
    Fields f(root, "", source_);
    const std::string hash = f.String("scene_hash", "scene content hash");
    const uint64_t seed = f.Unsigned("global_seed", "global seed");
    EVTRAJ_CHECK(hash == h.scene_hash && seed == h.seed, path.parent_path().string(),
                 ": this directory holds a dataset of scene hash ", hash, " with seed ", seed,
                 ", but this run has scene '", h.scene_name, "' hash ", h.scene_hash, " with seed ",
                 h.seed, "; use another --out directory or delete this one");
    Advance();
  }

  // The entry of lowest index not yet taken, or nullptr after the last.
  const TrajectoryInfo* Peek() const { return has_ ? &next_ : nullptr; }
  TrajectoryInfo Take() {
    TrajectoryInfo t = std::move(next_);
    Advance();
    return t;
  }

 private:
  void Advance() {
    nlohmann::json entry;
    std::string path;
    has_ = reader_.Next(&entry, &path);
    if (!has_) return;
    const int64_t previous = last_index_;
    next_ = InfoFromJson(Fields(entry, path, source_));
    EVTRAJ_CHECK(next_.index > previous, source_, ": ", path, "/index is ", next_.index,
                 ", expected entries in increasing index order (after ", previous, ")");
    last_index_ = next_.index;
  }

  std::string source_;
  detail::ManifestReader reader_;
  TrajectoryInfo next_;
  bool has_ = false;
  int64_t last_index_ = -1;
};
}  // namespace

void DatasetOptions::Validate() const {
  EVTRAJ_CHECK(!out_dir.empty(), "simulate: the output directory is empty; expected a path");
  EVTRAJ_CHECK(count >= 1 && count <= 100'000'000, "simulate: count = ", count,
               ", expected 1..100000000 trajectories");
  EVTRAJ_CHECK(shard_count >= 1, "simulate: shard count = ", shard_count, ", expected >= 1");
  EVTRAJ_CHECK(shard_index >= 0 && shard_index < shard_count, "simulate: shard ", shard_index, "/",
               shard_count, ", expected an index in 0..", shard_count - 1);
  EVTRAJ_CHECK(threads >= 1 && threads <= 1024, "simulate: threads = ", threads,
               ", expected 1..1024");
}

std::string TrajectoryFileName(int64_t index) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "trajectory_%06lld.csv", static_cast<long long>(index));
  return buf;
}

TrajectoryInfo DescribeTrajectory(const scene::GroundTruth& truth) {
  TrajectoryInfo info;
  const size_t nb = static_cast<size_t>(std::max(truth.num_balls, 1));
  info.rows = static_cast<int64_t>(truth.rows.size());
  info.bounces_in_view.assign(nb, 0);
  double duration_sum_us = 0, speed_sum = 0;
  for (size_t b = 0; b < nb; ++b) {
    int64_t first = -1, last = -1;
    double path_px = 0;
    const scene::BallState* prev = nullptr;
    for (size_t r = b; r < truth.rows.size(); r += nb) {
      const scene::BallState& s = truth.rows[r];
      if (s.in_view) {
        if (first < 0) first = s.t_us;
        last = s.t_us;
        if (prev != nullptr && prev->in_view)
          path_px += std::hypot(s.u_px - prev->u_px, s.v_px - prev->v_px);
        if (s.contact == scene::Contact::kTable) ++info.bounces_in_view[b];
      }
      prev = &s;
    }
    const double duration_us = first < 0 ? 0.0 : static_cast<double>(last - first);
    duration_sum_us += duration_us;
    if (duration_us > 0) speed_sum += path_px / (duration_us * 1e-6);
  }
  info.duration_in_view_us = std::llround(duration_sum_us / nb);
  info.mean_speed_pxps = speed_sum / nb;
  return info;
}

DatasetSummary SimulateDataset(const DatasetOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const std::string scene_text = ReadFile(options.scene_path);
  const scene::SceneModel scene = scene::ParseScene(scene_text, options.scene_path.string());
  const fs::path dir = options.out_dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  EVTRAJ_CHECK(!ec && fs::is_directory(dir), dir.string(), ": cannot create the output directory",
               ec ? ": " + ec.message() : "");

  ManifestHeader header{
      scene.content_hash,  scene.name,          options.seed,          options.count,
      options.shard_index, options.shard_count, scene.physics.step_us, scene.physics.substeps};
  const fs::path manifest_path = dir / "manifest.json";
  std::optional<OldEntries> old;
  if (fs::exists(manifest_path)) {
    old.emplace(manifest_path, header);
  } else {
    // The manifest is written before any trajectory: trajectories without one are foreign.
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      EVTRAJ_CHECK(!(name.starts_with("trajectory_") && name.ends_with(".csv")), dir.string(),
                   ": holds ", name,
                   " but no manifest.json, so its scene and seed are unknown; "
                   "use another --out directory or delete this one");
    }
  }
  if (!fs::exists(dir / "scene.json")) WriteFileAtomic(dir / "scene.json", scene_text);
  if (!fs::exists(manifest_path)) WriteManifest(manifest_path, header, {});

  // This shard's trajectories go by in blocks: memory holds one block's figures, whatever the
  // count, and the new manifest streams out block by block (renamed into place at the end).
  const int64_t total =
      (options.count - options.shard_index + options.shard_count - 1) / options.shard_count;
  const auto index_of = [&](int64_t j) { return options.shard_index + j * options.shard_count; };
  ManifestStream manifest(manifest_path, header);
  const auto ours = [&](int64_t i) {
    return i < options.count && i % options.shard_count == options.shard_index;
  };
  // old entries this run does not redo (another shard's, beyond the count) keep their place,
  // merged by index; `known` holds the block's own old entries, `foreign` the others read ahead
  std::map<int64_t, TrajectoryInfo> known;
  std::deque<TrajectoryInfo> foreign;
  const auto keep_old_before = [&](int64_t index) {
    for (; !foreign.empty() && foreign.front().index < index; foreign.pop_front())
      manifest.Add(foreign.front());
  };

  Progress progress("simulate", total, "traj", options.quiet);
  DatasetSummary summary;
  summary.trajectories = total;
  double duration_us = 0, bounces = 0, speed = 0;
  std::vector<TrajectoryInfo> results;
  std::vector<char> written;
  for (int64_t block = 0; block < total; block += kBlockTrajectories) {
    const size_t n = static_cast<size_t>(std::min(kBlockTrajectories, total - block));
    results.assign(n, TrajectoryInfo());
    written.assign(n, 0);
    known.clear();
    const int64_t last = index_of(block + static_cast<int64_t>(n) - 1);
    while (old && old->Peek() != nullptr && old->Peek()->index <= last) {
      TrajectoryInfo t = old->Take();
      if (ours(t.index))
        known[t.index] = std::move(t);
      else
        foreign.push_back(std::move(t));
    }
    // the error of the lowest index is rethrown, so the message does not depend on threads
    ParallelFor(static_cast<int64_t>(n), options.threads, [&](int64_t jj) {
      const size_t j = static_cast<size_t>(jj);
      const int64_t i = index_of(block + static_cast<int64_t>(jj));
      const fs::path path = dir / TrajectoryFileName(i);
      const int64_t lines = CountLines(path);
      const auto entry = known.find(i);
      if (entry != known.end() && lines == entry->second.rows + 1) {
        results[j] = entry->second;
      } else {
        // A whole file without figures is re-simulated in memory (not rewritten); one cut
        // short (also at a line boundary) is rewritten.
        Trajectory t = SimulateTrajectory(scene, options.seed, i);
        if (lines != static_cast<int64_t>(t.result.truth.rows.size()) + 1) {
          scene::WriteGroundTruth(path, t.result.truth);
          written[j] = 1;
        }
        TrajectoryInfo info = DescribeTrajectory(t.result.truth);
        info.index = i;
        info.file = path.filename().string();
        info.seed = t.seed;
        info.redraws = t.redraws;
        results[j] = std::move(info);
      }
      progress.Advance();
    });

    for (size_t j = 0; j < n; ++j) {
      const TrajectoryInfo& info = results[j];
      keep_old_before(info.index);
      manifest.Add(info);
      summary.written += written[j];
      summary.rejections += info.redraws;
      duration_us += static_cast<double>(info.duration_in_view_us);
      double b = 0;
      for (int nb : info.bounces_in_view) b += nb;
      bounces += info.bounces_in_view.empty() ? 0 : b / info.bounces_in_view.size();
      speed += info.mean_speed_pxps;
      if (options.collect_items) summary.items.push_back(info);
    }
  }
  progress.Finish();
  keep_old_before(INT64_MAX);
  while (old && old->Peek() != nullptr) manifest.Add(old->Take());
  manifest.Commit();

  summary.skipped = summary.trajectories - summary.written;
  const double count = static_cast<double>(std::max<int64_t>(summary.trajectories, 1));
  summary.mean_duration_in_view_s = duration_us * 1e-6 / count;
  summary.mean_bounces_in_view = bounces / count;
  summary.mean_speed_pxps = speed / count;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace evtraj::sim
