#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "evtraj/core/events/event_file.h"
#include "evtraj/core/track/tracker.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/hash.h"
#include "evtraj/core/util/progress.h"
#include "evtraj/core/util/quantile.h"
#include "evtraj/emulator/emulation.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/dataset.h"
#include "evtraj/study/options_json.h"
#include "stage_util.h"
#include "stages.h"

// The data stages: simulate, emulate + track (whole or in shards), and their keys.

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

json SimulateOptionsJson(const BenchConfig& c) {
  return {{"throws", c.dataset.throws}, {"seed", c.dataset.seed}};
}

json TrackOptionsJson(const BenchConfig& c) {
  return {{"emulation", c.EmulationJson()},
          {"tracker", c.tracker},
          {"seed", c.dataset.seed},
          {"event_format", "dat"}};
}

StageKey SimulateKey(const BenchConfig& c) {
  return KeyOf("simulate", {{"scene", HashFile(c.scene)}}, SimulateOptionsJson(c), kSimulateCode);
}

StageKey TrackKey(const BenchConfig& c, const StageKey& simulate) {
  return KeyOf("track", {{"simulate", simulate.hash}}, TrackOptionsJson(c), TrackCode(c));
}

namespace {

fs::path ShardDir(const StageCache& cache, const StageKey& track, int shard, int shards) {
  return cache.root() / "shards" / ("track-" + track.hash) /
         (std::to_string(shard) + "-of-" + std::to_string(shards));
}

// Sums of per-throw durations (whole µs) are exact in µs whatever the order of summation.
double RoundToMicroseconds(double seconds) { return std::round(seconds * 1e6) / 1e6; }

// Emulates and tracks the throws `indices` of `sim_dir` into out_dir/events and out_dir/tracks
// (or copies the projected ground truth when emulation is off). Every file depends on its throw
// only, so any sharding of the indices writes the same bytes.
json EmulateAndTrack(const StageContext& context, const fs::path& sim_dir, const fs::path& out_dir,
                     const std::vector<int64_t>& indices) {
  const BenchConfig& c = *context.config;
  const fs::path tracks_dir = out_dir / "tracks";
  fs::create_directories(tracks_dir);
  json summary = {{"emulation", c.emulation.enabled}, {"trajectories", indices.size()}};
  const fs::path truth_dir = out_dir / "truth";
  fs::create_directories(truth_dir);
  if (!c.emulation.enabled) {
    for (int64_t i : indices) {
      const Track truth = ReadTrack(sim_dir / TrajectoryName(i, ".csv"), 0, /*in_view_only=*/true);
      WriteTrack(tracks_dir / TrajectoryName(i, ".csv"), truth);
      WriteTrack(truth_dir / TrajectoryName(i, ".csv"), truth);
    }
    return summary;
  }
  emulator::EmulateDirectoryOptions e;
  e.in_dir = sim_dir;
  e.out_dir = out_dir / "events";
  e.format = EventFormat::kDat;
  e.threads = c.dataset.threads;
  e.seed = c.dataset.seed;
  e.quiet = context.quiet;
  e.program_version = context.program_version;
  e.emulation = c.emulation.options;
  const emulator::EmulateDirectorySummary es = emulator::EmulateDirectory(e);
  summary["events"] = es.events;
  summary["frames"] = es.frames;
  summary["simulated_seconds"] = RoundToMicroseconds(es.simulated_seconds);
  summary["emulate_seconds"] = es.wall_seconds;
  const TrackerOptions& tracker = c.tracker;
  Progress progress("track", static_cast<int64_t>(indices.size()), "traj", context.quiet);
  int64_t losses = 0;
  for (int64_t i : indices) {
    const TrackResult result =
        TrackEvents(ReadEvents(e.out_dir / TrajectoryName(i, ".dat")), tracker);
    WriteTrack(tracks_dir / TrajectoryName(i, ".csv"), result.track);
    // the ground truth it tracked: the projected centre while in view, on the events' clock
    WriteTrack(truth_dir / TrajectoryName(i, ".csv"),
               ReadTrack(e.out_dir / TrajectoryName(i, ".csv"), 0, /*in_view_only=*/true));
    losses += result.losses;
    progress.Advance();
  }
  progress.Finish();
  summary["tracker_losses"] = losses;
  return summary;
}

// Tracker error against the projected ground truth (interpolated at the tracker's times, while
// the ball is in view), over throws 0..n-1 of a track stage directory, in throw order.
void AddTrackerErrors(const fs::path& dir, int64_t n, json* summary) {
  std::vector<double> errors;
  int64_t lost_trajectories = 0;
  for (int64_t i = 0; i < n; ++i) {
    const Track track = ReadTrack(dir / "tracks" / TrajectoryName(i, ".csv"));
    lost_trajectories += track.size() < 2 ? 1 : 0;
    const Track truth = ReadTrack(dir / "truth" / TrajectoryName(i, ".csv"));
    for (const TrackPoint& p : track) {
      if (const auto at = InterpolateTrack(truth, p.t_us))
        errors.push_back(std::hypot(p.u_px - at->u_px, p.v_px - at->v_px));
    }
  }
  double mean = 0;
  for (double x : errors) mean += x;
  mean = errors.empty() ? 0 : mean / errors.size();
  const double p95 = errors.empty() ? 0 : Quantile(errors, 0.95);
  (*summary)["trajectories"] = n;
  (*summary)["tracker_error_mean_px"] = mean;
  (*summary)["tracker_error_p95_px"] = p95;
  (*summary)["tracker_points_compared"] = errors.size();
  (*summary)["trajectories_without_track"] = lost_trajectories;
}

// Hard links (a copy where links fail) of the regular files of `from` into `to`, but its manifest.
void LinkFiles(const fs::path& from, const fs::path& to) {
  if (!fs::is_directory(from)) return;
  fs::create_directories(to);
  for (const auto& entry : fs::directory_iterator(from)) {
    if (!entry.is_regular_file() || entry.path().filename() == "manifest.json") continue;
    const fs::path target = to / entry.path().filename();
    std::error_code ec;
    fs::create_hard_link(entry.path(), target, ec);
    if (ec) fs::copy_file(entry.path(), target, fs::copy_options::overwrite_existing);
  }
}

}  // namespace

json RunDataShard(const StageContext& context, int shard, int shards) {
  const BenchConfig& c = *context.config;
  EVTRAJ_CHECK(shards >= 1 && shard >= 0 && shard < shards, "data shard ", shard, " of ", shards,
               ": expected 0 <= shard < shards");
  const StageKey track_key = TrackKey(c, SimulateKey(c));
  const fs::path dir = ShardDir(*context.cache, track_key, shard, shards);
  const fs::path marker = dir / "complete.json";
  if (fs::exists(marker)) return json::parse(ReadFile(marker));
  const auto start = std::chrono::steady_clock::now();
  // Simulation and emulation resume on their own; tracking is redone (it is cheap).
  sim::DatasetOptions o;
  o.scene_path = c.scene;
  o.out_dir = dir / "sim";
  o.count = c.dataset.throws;
  o.seed = c.dataset.seed;
  o.shard_index = shard;
  o.shard_count = shards;
  o.threads = c.dataset.threads;
  o.quiet = context.quiet;
  sim::SimulateDataset(o);
  std::vector<int64_t> indices;
  for (int64_t i = shard; i < c.dataset.throws; i += shards) indices.push_back(i);
  json summary = EmulateAndTrack(context, o.out_dir, dir, indices);
  summary["shard"] = shard;
  summary["shards"] = shards;
  summary["seconds"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteFileAtomic(marker, summary.dump(2) + "\n");
  return summary;
}

bool DataShardComplete(const StageContext& context, int shard, int shards) {
  const StageKey track_key = TrackKey(*context.config, SimulateKey(*context.config));
  return fs::exists(ShardDir(*context.cache, track_key, shard, shards) / "complete.json");
}

StageOutput SimulateStage(const StageContext& context) {
  const BenchConfig& c = *context.config;
  return RunCached(context, SimulateKey(c), [&](const fs::path& dir) {
    sim::DatasetOptions o;
    o.scene_path = c.scene;
    o.out_dir = dir / "sim";
    o.count = c.dataset.throws;
    o.seed = c.dataset.seed;
    o.threads = c.dataset.threads;
    o.quiet = context.quiet;
    const sim::DatasetSummary s = sim::SimulateDataset(o);
    return json{{"trajectories", s.trajectories},
                {"rejections", s.rejections},
                {"mean_duration_in_view_s", s.mean_duration_in_view_s},
                {"mean_bounces_in_view", s.mean_bounces_in_view},
                {"mean_speed_pxps", s.mean_speed_pxps},
                {"seconds", s.seconds}};
  });
}

StageOutput TrackStage(const StageContext& context, const StageOutput& simulated) {
  const BenchConfig& c = *context.config;
  return RunCached(context, TrackKey(c, simulated.key), [&](const fs::path& dir) {
    const int64_t n = c.dataset.throws;
    if (context.shards == 0) {
      std::vector<int64_t> all(static_cast<size_t>(n));
      for (int64_t i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
      json summary = EmulateAndTrack(context, simulated.dir / "sim", dir, all);
      if (c.emulation.enabled) AddTrackerErrors(dir, n, &summary);
      return summary;
    }
    // Collect the data shards (`evtraj bench --job data`): link their files into the stage and
    // sum their counts; the errors are computed over all throws as in the unsharded run.
    json summary = {{"emulation", c.emulation.enabled}, {"shards", context.shards}};
    int64_t events = 0, frames = 0, losses = 0;
    double simulated_s = 0, emulate_s = 0;
    for (int k = 0; k < context.shards; ++k) {
      const fs::path shard_dir =
          ShardDir(*context.cache, TrackKey(c, simulated.key), k, context.shards);
      EVTRAJ_CHECK(fs::exists(shard_dir / "complete.json"), "track: data shard ", k, " of ",
                   context.shards, " is not complete (", shard_dir,
                   "); run its job first: evtraj bench --job data --task ", k, " --shards ",
                   context.shards);
      const json s = json::parse(ReadFile(shard_dir / "complete.json"));
      LinkFiles(shard_dir / "tracks", dir / "tracks");
      LinkFiles(shard_dir / "truth", dir / "truth");
      if (c.emulation.enabled) {
        LinkFiles(shard_dir / "events", dir / "events");
        fs::copy_file(shard_dir / "events" / "manifest.json",
                      dir / "events" /
                          ("manifest-" + std::to_string(k) + "-of-" +
                           std::to_string(context.shards) + ".json"));
        events += s.at("events").get<int64_t>();
        frames += s.at("frames").get<int64_t>();
        losses += s.at("tracker_losses").get<int64_t>();
        simulated_s += s.at("simulated_seconds").get<double>();
        emulate_s += s.at("emulate_seconds").get<double>();
      }
    }
    summary["trajectories"] = n;
    if (c.emulation.enabled) {
      summary["events"] = events;
      summary["frames"] = frames;
      summary["simulated_seconds"] = RoundToMicroseconds(simulated_s);
      summary["emulate_seconds"] = emulate_s;
      summary["tracker_losses"] = losses;
      AddTrackerErrors(dir, n, &summary);
    }
    return summary;
  });
}

std::vector<TrackedThrow> LoadTracks(const StageOutput& tracked, int64_t count) {
  std::vector<TrackedThrow> out(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    out[i].track = ReadTrack(tracked.dir / "tracks" / TrajectoryName(i, ".csv"));
    out[i].truth = ReadTrack(tracked.dir / "truth" / TrajectoryName(i, ".csv"));
  }
  return out;
}

std::vector<Track> TracksOf(const std::vector<TrackedThrow>& tracked) {
  std::vector<Track> out;
  out.reserve(tracked.size());
  for (const TrackedThrow& t : tracked) out.push_back(t.track);
  return out;
}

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

}  // namespace evtraj::study
