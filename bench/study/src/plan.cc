#include "evtraj/study/plan.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/parallel_for.h"
#include "evtraj/core/util/progress.h"
#include "stages.h"
#include "tracker_bias_apply.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The train tasks: runs known up front once each (the main run is also a point of Fig. 4), then
// the Fig. 5a runs, whose windows are known only once the tracks are.
std::vector<RunSlot> TrainSlots(const BenchConfig& config) {
  std::vector<RunSlot> slots;
  std::set<std::string> seen;
  for (const RunSlot& slot : StudySlots(config)) {
    const std::string id = slot.same_time_span
                               ? slot.spec.strategy + "/" + std::to_string(slot.spec.parameter)
                               : slot.spec.Label();
    if (seen.insert(id).second) slots.push_back(slot);
  }
  return slots;
}

bool WindowSweepOnly(const RunSlot& slot) {
  return slot.figure == "fig4a" || slot.figure == "fig4b";
}

// The study's data sets, one per dataset seed, each with the config its stages are keyed by
// (the study's own, study.cc: BenchConfig::ForDatasetSeed).
std::vector<BenchConfig> DataSetConfigs(const BenchConfig& config) {
  std::vector<BenchConfig> sets;
  for (uint64_t seed : config.dataset.AllSeeds()) sets.push_back(config.ForDatasetSeed(seed));
  return sets;
}

// "data set 7: " before a task's text when the study has several data sets.
std::string DataSetPrefix(const BenchConfig& config, size_t set) {
  const std::vector<uint64_t> seeds = config.dataset.AllSeeds();
  return seeds.size() > 1 ? "data set " + std::to_string(seeds[set]) + ": " : "";
}

// Data task i is shard i % shards of data set i / shards.
struct DataTask {
  size_t set;
  int shard;
};
DataTask DataTaskOf(int task, int shards) {
  return {static_cast<size_t>(task / shards), task % shards};
}

int64_t ShardThrows(const BenchConfig& config, int shard, int shards) {
  return (config.dataset.throws - shard + shards - 1) / shards;
}

// The train job's tasks in order: per data set, each run of TrainSlots once per seed it is
// trained with.
struct TrainTask {
  size_t set;
  RunSlot slot;
  uint64_t seed;
};
std::vector<TrainTask> TrainTasks(const BenchConfig& config) {
  std::vector<TrainTask> tasks;
  for (size_t set = 0; set < config.dataset.AllSeeds().size(); ++set)
    for (const RunSlot& slot : TrainSlots(config))
      for (uint64_t seed : config.RunSeeds(WindowSweepOnly(slot)))
        tasks.push_back({set, slot, seed});
  return tasks;
}

std::string SlotText(const RunSlot& slot) {
  if (!slot.same_time_span) return slot.figure + " " + slot.spec.Label();
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s %s %s%g (windows of its mean rate)", slot.figure.c_str(),
                slot.spec.strategy.c_str(), slot.spec.strategy == "spatial" ? "D" : "F",
                slot.spec.parameter);
  return buf;
}

struct Context {
  BenchConfig config;
  StageCache cache;
  StageContext stage;
  Context(const BenchConfig& c, const StudyOptions& o)
      : config(WithThreads(c, o.threads)), cache(o.cache_dir) {
    stage = {&config, &cache, o.program_version, o.quiet, o.shards};
  }
  Context(const Context&) = delete;
};

// The inputs of a train task, which need the collected tracks.
struct TrainInputs {
  StageOutput tracked;
  std::vector<Track> tracks;
  std::vector<Track> recorded;
  std::string recorded_hash = "none";
};

TrainInputs LoadTrainInputs(const Context& c) {
  const StageKey track_key = TrackKey(c.config, SimulateKey(c.config));
  EVTRAJ_CHECK(c.cache.IsComplete(track_key), "train: the track stage ", track_key.hash,
               " is not complete in ", c.cache.root(), "; run the collect job first");
  TrainInputs in;
  in.tracked = TrackStage(c.stage, SimulateStage(c.stage));
  in.tracks = TracksOf(LoadStudyTracks(c.config, &in.tracked));
  if (c.config.recorded.enabled) {
    in.recorded = ReadRecordedTrajectories(c.config.recorded.path);
    in.recorded_hash = HashRecordedDir(c.config.recorded.path);
  }
  return in;
}

// The run a train task trains: Fig. 5a windows come from the first data set's mean rates, as in
// the study (study.cc RunSweep), so every data set trains the same run.
RunSpec TrainRun(const BenchConfig& config, const StudyOptions& options, const TrainTask& task,
                 const TrainInputs& in) {
  if (task.set == 0 || !task.slot.same_time_span) return ResolveSlot(config, task.slot, in.tracks);
  const Context first(DataSetConfigs(config)[0], options);
  return ResolveSlot(first.config, task.slot, LoadTrainInputs(first).tracks);
}

// Throws emulated so far in data shard `shard` of the data set `config` (each throw's .json is
// written last).
int64_t ShardThrowsEmulated(const BenchConfig& config, const StudyOptions& options, int shard,
                            int shards) {
  const BenchConfig c = WithThreads(config, options.threads);
  const fs::path events = options.cache_dir / "shards" /
                          ("track-" + TrackKey(c, SimulateKey(c)).hash) /
                          (std::to_string(shard) + "-of-" + std::to_string(shards)) / "events";
  int64_t done = 0;
  std::error_code ec;
  for (fs::directory_iterator it(events, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    done += name.rfind("trajectory_", 0) == 0 && it->path().extension() == ".json" ? 1 : 0;
  }
  return done;
}

void CheckTask(const StudyPlan& plan, const std::string& job, int task) {
  const PlanJob& j = plan.Job(job);
  EVTRAJ_CHECK(task >= 0 && task < static_cast<int>(j.tasks.size()), "plan job ", job, ": task ",
               task, " out of range (it has ", j.tasks.size(), " tasks, 0..", j.tasks.size() - 1,
               ")");
}

}  // namespace

const PlanJob& StudyPlan::Job(const std::string& name) const {
  for (const PlanJob& j : jobs)
    if (j.name == name) return j;
  Fail("plan: no job '", name, "' (expected data, collect, train or aggregate)");
}

StudyPlan MakePlan(const BenchConfig& config, int shards) {
  EVTRAJ_CHECK(shards >= 1 && shards <= config.dataset.throws, "plan: --shards ", shards,
               " out of range (expected 1..", config.dataset.throws, ", the throw count)");
  StudyPlan plan;
  plan.config_name = config.name;
  plan.shards = shards;
  const size_t sets = config.dataset.AllSeeds().size();
  PlanJob data{"data", {}, {}};
  PlanJob collect{"collect", {}, {"data"}};
  for (size_t set = 0; set < sets; ++set) {
    for (int k = 0; k < shards; ++k) {
      data.tasks.push_back(DataSetPrefix(config, set) + "shard " + std::to_string(k) + "/" +
                           std::to_string(shards) + ": " +
                           std::to_string(ShardThrows(config, k, shards)) + " throws simulated, " +
                           (config.emulation.enabled ? "emulated and tracked" : "projected"));
    }
    collect.tasks.push_back(DataSetPrefix(config, set) +
                            "link the shards into the track stage, tracker errors");
  }
  plan.jobs.push_back(data);
  plan.jobs.push_back(collect);
  PlanJob train{"train", {}, {"collect"}};
  for (const TrainTask& t : TrainTasks(config))
    train.tasks.push_back(DataSetPrefix(config, t.set) + SlotText(t.slot) + ", seed " +
                          std::to_string(t.seed));
  plan.jobs.push_back(train);
  plan.jobs.push_back({"aggregate",
                       {std::string(config.recorded.enabled ? "sim-to-real training, " : "") +
                        "rates, report and plots into results/" + config.name},
                       {"train"}});
  return plan;
}

std::string FormatPlan(const StudyPlan& plan) {
  std::ostringstream out;
  out << "plan of study '" << plan.config_name << "' (" << plan.shards << " data shards):\n";
  for (const PlanJob& j : plan.jobs) {
    out << "  job " << j.name << ": " << j.tasks.size()
        << (j.tasks.size() == 1 ? " task" : " tasks");
    if (!j.after.empty()) {
      out << ", after";
      for (const auto& a : j.after) out << " " << a;
    }
    out << "\n";
    for (size_t t = 0; t < j.tasks.size(); ++t) out << "    [" << t << "] " << j.tasks[t] << "\n";
  }
  return out.str();
}

json PlanToJson(const StudyPlan& plan) {
  json jobs = json::array();
  for (const PlanJob& j : plan.jobs)
    jobs.push_back({{"name", j.name}, {"tasks", j.tasks}, {"after", j.after}});
  return {{"config", plan.config_name}, {"shards", plan.shards}, {"jobs", jobs}};
}

void RunPlanTask(const BenchConfig& config, const StudyOptions& options, const std::string& job,
                 int task) {
  EVTRAJ_CHECK(options.shards >= 1, "plan task: the plan's shard count is needed (--shards N)");
  const StudyPlan plan = MakePlan(config, options.shards);
  CheckTask(plan, job, task);
  const std::vector<BenchConfig> sets = DataSetConfigs(config);
  if (job == "data") {
    const DataTask t = DataTaskOf(task, options.shards);
    Context c(sets[t.set], options);
    RunDataShard(c.stage, t.shard, options.shards);
  } else if (job == "collect") {
    Context c(sets[static_cast<size_t>(task)], options);
    TrackStage(c.stage, SimulateStage(c.stage));
  } else if (job == "train") {
    const TrainTask t = TrainTasks(config)[static_cast<size_t>(task)];
    Context c(sets[t.set], options);
    const TrainInputs in = LoadTrainInputs(c);
    const RunSpec spec = TrainRun(config, options, t, in);
    // A Fig. 5a run whose windows equal a run known up front is that run's task (if that run
    // is trained with this seed: a Fig. 4-only run may have fewer).
    if (t.slot.same_time_span) {
      for (const TrainTask& other : TrainTasks(config)) {
        if (!other.slot.same_time_span && other.set == t.set && other.seed == t.seed &&
            other.slot.spec.Label() == spec.Label()) {
          if (!options.quiet)
            std::fprintf(stderr, "train task %d: %s is trained by another task\n", task,
                         spec.Label().c_str());
          return;
        }
      }
    }
    TrainStage(c.stage, in.tracked, in.recorded_hash,
               SampleAndWindow(c.config, in.tracks, in.recorded, spec), t.seed);
  } else {
    RunStudy(config, options);
  }
}

bool PlanTaskComplete(const BenchConfig& config, const StudyOptions& options,
                      const std::string& job, int task) {
  const StudyPlan plan = MakePlan(config, options.shards);
  CheckTask(plan, job, task);
  StudyOptions quiet = options;
  quiet.quiet = true;
  const std::vector<BenchConfig> sets = DataSetConfigs(config);
  auto tracked = [&](size_t set) {
    const Context c(sets[set], quiet);
    return c.cache.IsComplete(TrackKey(c.config, SimulateKey(c.config)));
  };
  if (job == "data") {
    const DataTask t = DataTaskOf(task, options.shards);
    Context c(sets[t.set], quiet);
    return tracked(t.set) || DataShardComplete(c.stage, t.shard, options.shards);
  }
  if (job == "collect") return tracked(static_cast<size_t>(task));
  if (job == "train") {
    const TrainTask t = TrainTasks(config)[static_cast<size_t>(task)];
    if (!tracked(t.set) || !tracked(0)) return false;
    const Context c(sets[t.set], quiet);
    const TrainInputs in = LoadTrainInputs(c);
    return c.cache.IsComplete(TrainKey(c.config, in.tracked.key, in.recorded_hash,
                                       TrainRun(config, quiet, t, in), t.seed));
  }
  return false;
}

json RunPlanLocally(const BenchConfig& config, const StudyOptions& options, int parallel) {
  EVTRAJ_CHECK(parallel >= 1 && parallel <= 256, "--jobs ", parallel,
               " out of range (expected 1..256)");
  const StudyPlan plan = MakePlan(config, options.shards);
  StudyOptions task_options = options;
  task_options.threads = 1;
  task_options.quiet = true;
  for (const PlanJob& job : plan.jobs) {
    if (job.name == "aggregate") break;
    std::vector<int> remaining;
    for (int t = 0; t < static_cast<int>(job.tasks.size()); ++t)
      if (!PlanTaskComplete(config, options, job.name, t)) remaining.push_back(t);
    Progress progress("plan " + job.name, static_cast<int64_t>(remaining.size()), "tasks",
                      options.quiet);
    std::mutex mutex;
    const int n = std::max(1, std::min<int>(parallel, static_cast<int>(remaining.size())));
    // The data tasks run quietly side by side: count the throws they have emulated instead.
    std::atomic<bool> joined{false};
    std::thread monitor;
    if (job.name == "data" && config.emulation.enabled && !options.quiet && !remaining.empty()) {
      monitor = std::thread([&] {
        const std::vector<BenchConfig> sets = DataSetConfigs(config);
        auto count = [&] {
          int64_t done = 0;
          for (int t : remaining) {
            const DataTask d = DataTaskOf(t, plan.shards);
            done += ShardThrowsEmulated(sets[d.set], options, d.shard, plan.shards);
          }
          return done;
        };
        const int64_t before = count();
        int64_t total = 0;
        for (int t : remaining) total += ShardThrows(config, t % plan.shards, plan.shards);
        Progress throws("plan data: emulate", total - before, "throws", false);
        int64_t seen = before;
        while (!joined) {
          for (int i = 0; i < 20 && !joined; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
          const int64_t now = count();
          throws.Advance(now - seen);
          seen = now;
        }
        throws.Finish();
      });
    }
    // the lowest failing task's error is rethrown once all have stopped (ParallelFor)
    std::exception_ptr error;
    try {
      ParallelFor(static_cast<int64_t>(remaining.size()), n, [&](int64_t i) {
        RunPlanTask(config, task_options, job.name, remaining[static_cast<size_t>(i)]);
        std::lock_guard lock(mutex);
        progress.Advance();
      });
    } catch (...) {
      error = std::current_exception();
    }
    joined = true;
    if (monitor.joinable()) monitor.join();
    if (error) std::rethrow_exception(error);
    progress.Finish();
  }
  StudyOptions aggregate = options;
  aggregate.threads = parallel;
  return RunStudy(config, aggregate);
}

std::string FormatPlanStatus(const BenchConfig& config, const StudyOptions& options) {
  const StudyPlan plan = MakePlan(config, options.shards);
  std::ostringstream out;
  out << "study '" << config.name << "', cache " << options.cache_dir.string() << ", "
      << plan.shards << " data shards:\n";
  for (const PlanJob& job : plan.jobs) {
    if (job.name == "aggregate") {
      const fs::path results = options.results_dir.empty()
                                   ? fs::path("results") / config.name / "results.json"
                                   : options.results_dir / "results.json";
      out << "  aggregate  " << (fs::exists(results) ? "results written: " : "no results yet: ")
          << results.string() << "\n";
      continue;
    }
    int complete = 0;
    std::vector<int> pending;
    for (int t = 0; t < static_cast<int>(job.tasks.size()); ++t) {
      if (PlanTaskComplete(config, options, job.name, t)) {
        ++complete;
      } else {
        pending.push_back(t);
      }
    }
    char head[64];
    std::snprintf(head, sizeof head, "  %-10s %d/%zu tasks complete", job.name.c_str(), complete,
                  job.tasks.size());
    out << head;
    if (!pending.empty() && pending.size() <= 12) {
      out << "; pending:";
      for (int t : pending) out << " " << t;
    }
    out << "\n";
    // A data shard in progress: how many of its throws are emulated.
    if (job.name == "data" && config.emulation.enabled) {
      const std::vector<BenchConfig> sets = DataSetConfigs(config);
      for (int t : pending) {
        const DataTask d = DataTaskOf(t, plan.shards);
        out << "             " << DataSetPrefix(config, d.set) << "shard " << d.shard << ": "
            << ShardThrowsEmulated(sets[d.set], options, d.shard, plan.shards) << "/"
            << ShardThrows(config, d.shard, plan.shards) << " throws emulated\n";
      }
    }
  }
  return out.str();
}

}  // namespace evtraj::study
