// The study as a job graph (plan.h): its shape, its tasks run one by one in any order (as Slurm
// array tasks would) or concurrently (--jobs) give the files and figures of the plain run, and
// the Slurm submission (slurm.h) against a stand-in sbatch that records what it was asked.
#include "evtraj/study/plan.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/cache.h"
#include "evtraj/study/config.h"
#include "evtraj/study/slurm.h"
#include "evtraj/study/study.h"

namespace evtraj::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string TinyConfig(int throws, bool emulation) {
  return R"({
    "name": "tinyplan",
    "scene": ")" +
         (fs::path(EVTRAJ_SOURCE_DIR) / "scenes/icub_table.json").string() + R"(",
    "dataset": {"throws": )" +
         std::to_string(throws) + R"(, "seed": 3, "flips": true, "threads": 2},
    "split": {"train": )" +
         std::to_string(2 * throws - 4) + R"(, "validation": 2, "test": 2},
    "emulation": {"enabled": )" +
         (emulation ? "true" : "false") + R"(},
    "windows": {"w_in": 10, "w_out": 15, "w_out_sweep": [15, 20], "w_in_sweep": [], "sweep_d_px": 4},
    "sampling": {"spatial_d_px": [4], "fixed_f_ms": [10], "input_window_ms": 60, "output_window_ms": 90},
    "training": {"epochs": 2, "batch": 64, "learning_rate": 0.01,
                 "hidden": 8, "decoder": "repeat", "seed": 1, "threads": 2},
    "baselines": {"enabled": true, "restitution": 0.8},
    "recorded": {"enabled": false}
  })";
}

struct Scratch {
  fs::path root;
  explicit Scratch(const std::string& name)
      : root(fs::temp_directory_path() /
             ("evtraj_plan_test_" + name + "_" + std::to_string(getpid()))) {
    fs::remove_all(root);
    fs::create_directories(root);
  }
  ~Scratch() { fs::remove_all(root); }
  StudyOptions Options(const std::string& name, int shards = 0) const {
    StudyOptions o;
    o.cache_dir = root / name / "cache";
    o.results_dir = root / name / "results";
    o.quiet = true;
    o.shards = shards;
    return o;
  }
};

// Every file of the track stage (tracks, events, ground truth, previews) but the manifests.
std::map<std::string, std::string> TrackFiles(const fs::path& cache) {
  std::map<std::string, std::string> files;
  for (const auto& stage : fs::directory_iterator(cache / "track")) {
    if (!stage.is_directory()) continue;  // the stages' lock files
    for (const auto& e : fs::recursive_directory_iterator(stage.path()))
      if (e.is_regular_file() && e.path().filename().string().rfind("trajectory_", 0) == 0)
        files[fs::relative(e.path(), stage.path()).string()] = ReadFile(e.path());
  }
  return files;
}

// The figures of every run (timings left out).
json Figures(const json& results) {
  json out;
  for (const auto& [label, run] : results["runs"].items())
    out[label] = {run["test"], run["windows"]};
  out["track"] = results["track"];
  out["track"].erase("emulate_seconds");
  out["track"].erase("shards");
  out["track"].erase("stage_seconds");
  return out;
}

TEST(Plan, HasTheDataCollectTrainAggregateChain) {
  const BenchConfig config = ParseBenchConfig(TinyConfig(8, false), "tiny.json", "/");
  const StudyPlan plan = MakePlan(config, 3);
  ASSERT_EQ(plan.jobs.size(), 4u);
  EXPECT_EQ(plan.Job("data").tasks.size(), 3u);
  EXPECT_NE(plan.Job("data").tasks[2].find("2 throws"), std::string::npos);  // 8 = 3 + 3 + 2
  EXPECT_EQ(plan.Job("collect").after, std::vector<std::string>{"data"});
  // main (= the Fig. 4a point w_out 15), Fig. 4a w_out 20, Fig. 5a spatial and fixed
  EXPECT_EQ(plan.Job("train").tasks.size(), 4u);
  EXPECT_EQ(plan.Job("train").after, std::vector<std::string>{"collect"});
  EXPECT_EQ(plan.Job("aggregate").after, std::vector<std::string>{"train"});
  EXPECT_NE(FormatPlan(plan).find("job train: 4 tasks, after collect"), std::string::npos);
  EXPECT_THROW(MakePlan(config, 0), Error);
  EXPECT_THROW(MakePlan(config, 9), Error);
  EXPECT_THROW(plan.Job("nope"), Error);
}

TEST(Plan, FigureFourOnlyRunsTrainWithSweepSeeds) {
  json j = json::parse(TinyConfig(8, false));
  j["training"]["seeds"] = {1, 2, 3};
  j["windows"]["sweep_seeds"] = 1;
  const BenchConfig config = ParseBenchConfig(j.dump(), "tiny.json", "/");
  const std::vector<std::string> tasks = MakePlan(config, 1).Job("train").tasks;
  // main (also the Fig. 4a point w_out 15) x3, Fig. 4a w_out 20 x1, Fig. 5a spatial and fixed x3
  ASSERT_EQ(tasks.size(), 10u);
  int sweep_only = 0;
  for (const std::string& t : tasks) sweep_only += t.find("out20") != std::string::npos;
  EXPECT_EQ(sweep_only, 1) << FormatPlan(MakePlan(config, 1));
  EXPECT_EQ(config.RunSeeds(true), std::vector<uint64_t>{1});
  EXPECT_EQ(config.RunSeeds(false), (std::vector<uint64_t>{1, 2, 3}));
  j["windows"]["sweep_seeds"] = -1;
  EXPECT_THROW(ParseBenchConfig(j.dump(), "tiny.json", "/"), Error);
}

TEST(Plan, TasksInAnyOrderGiveThePlainRunsFilesAndFigures) {
  Scratch scratch("order");
  const BenchConfig config = ParseBenchConfig(TinyConfig(3, true), "tiny.json", "/");
  const json plain = RunStudy(config, scratch.Options("plain"));

  const StudyOptions sharded = scratch.Options("sharded", 2);
  // Training before the tracks are collected names the job to run first.
  try {
    RunPlanTask(config, sharded, "train", 0);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collect"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RunPlanTask(config, sharded, "data", 2), Error);  // 2 shards: tasks 0 and 1
  EXPECT_FALSE(PlanTaskComplete(config, sharded, "data", 1));
  RunPlanTask(config, sharded, "data", 1);
  EXPECT_TRUE(PlanTaskComplete(config, sharded, "data", 1));
  EXPECT_FALSE(PlanTaskComplete(config, sharded, "data", 0));
  RunPlanTask(config, sharded, "data", 0);
  RunPlanTask(config, sharded, "collect", 0);
  const int trains = static_cast<int>(MakePlan(config, 2).Job("train").tasks.size());
  for (int t = trains - 1; t >= 0; --t) RunPlanTask(config, sharded, "train", t);
  for (int t = 0; t < trains; ++t) EXPECT_TRUE(PlanTaskComplete(config, sharded, "train", t)) << t;
  RunPlanTask(config, sharded, "aggregate", 0);
  const json results = json::parse(ReadFile(sharded.results_dir / "results.json"));

  EXPECT_EQ(TrackFiles(sharded.cache_dir), TrackFiles(scratch.Options("plain").cache_dir));
  EXPECT_EQ(TrackFiles(sharded.cache_dir).size(),
            3u * 6);  // events/.dat .csv .json .png, tracks/.csv, truth/.csv
  EXPECT_EQ(Figures(results), Figures(plain));
  EXPECT_NE(FormatPlanStatus(config, sharded).find("train      4/4 tasks complete"),
            std::string::npos)
      << FormatPlanStatus(config, sharded);
}

TEST(Plan, LocalJobsGiveThePlainRunsFigures) {
  Scratch scratch("jobs");
  const BenchConfig config = ParseBenchConfig(TinyConfig(8, false), "tiny.json", "/");
  const json plain = RunStudy(config, scratch.Options("plain"));
  const json jobs = RunPlanLocally(config, scratch.Options("jobs", 3), 2);
  EXPECT_EQ(Figures(jobs), Figures(plain));
  EXPECT_EQ(TrackFiles(scratch.Options("jobs").cache_dir),
            TrackFiles(scratch.Options("plain").cache_dir));
  EXPECT_THROW(RunPlanLocally(config, scratch.Options("jobs", 3), 0), Error);
}

// Complete stages of `stage` in the cache.
int CompleteStages(const fs::path& cache, const std::string& stage) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(cache / stage))
    n += e.is_directory() && fs::exists(e.path() / "complete.json");
  return n;
}

TEST(Plan, EveryDataSetIsTasksAndTheAggregateTrainsNothing) {
  Scratch scratch("datasets");
  json j = json::parse(TinyConfig(8, false));
  j["dataset"]["seeds"] = {3, 4};
  const BenchConfig config = ParseBenchConfig(j.dump(), "tiny.json", "/");
  const json plain = RunStudy(config, scratch.Options("plain"));

  const StudyPlan plan = MakePlan(config, 2);
  ASSERT_EQ(plan.Job("data").tasks.size(), 4u);  // 2 data sets x 2 shards
  ASSERT_EQ(plan.Job("collect").tasks.size(), 2u);
  ASSERT_EQ(plan.Job("train").tasks.size(), 8u);  // 4 runs per data set
  EXPECT_EQ(plan.Job("data").tasks[3].rfind("data set 4: shard 1/2", 0), 0u) << FormatPlan(plan);
  EXPECT_EQ(plan.Job("train").tasks[4].rfind("data set 4: ", 0), 0u) << FormatPlan(plan);

  const StudyOptions sharded = scratch.Options("sharded", 2);
  for (const char* job : {"data", "collect", "train"})
    for (int t = static_cast<int>(plan.Job(job).tasks.size()) - 1; t >= 0; --t)
      RunPlanTask(config, sharded, job, t);
  for (int t = 0; t < 8; ++t) EXPECT_TRUE(PlanTaskComplete(config, sharded, "train", t)) << t;
  const int trained = CompleteStages(sharded.cache_dir, "train");
  EXPECT_EQ(trained, CompleteStages(scratch.Options("plain").cache_dir, "train"));
  RunPlanTask(config, sharded, "aggregate", 0);
  EXPECT_EQ(CompleteStages(sharded.cache_dir, "train"), trained);  // all trained by tasks
  EXPECT_EQ(CompleteStages(sharded.cache_dir, "track"), 2);
  const json results = json::parse(ReadFile(sharded.results_dir / "results.json"));
  EXPECT_EQ(Figures(results), Figures(plain));
}

TEST(Slurm, ArraySpecCompressesRuns) {
  EXPECT_EQ(ArraySpec({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
  EXPECT_EQ(ArraySpec({3}), "3");
}

TEST(Slurm, SubmitsTheChainAndResubmitsOnlyWhatIsIncomplete) {
  Scratch scratch("slurm");
  const fs::path log = scratch.root / "sbatch.log", cancel_log = scratch.root / "scancel.log";
  const fs::path sbatch = scratch.root / "sbatch", scancel = scratch.root / "scancel";
  // A stand-in sbatch: records its arguments, answers "<id>;cluster" like --parsable does.
  WriteFileAtomic(sbatch, "#!/bin/sh\necho \"$@\" >> '" + log.string() +
                              "'\necho \"$((100 + $(wc -l < '" + log.string() + "')));cluster\"\n");
  WriteFileAtomic(scancel, "#!/bin/sh\necho \"$@\" >> '" + cancel_log.string() + "'\n");
  fs::permissions(sbatch, fs::perms::owner_all);
  fs::permissions(scancel, fs::perms::owner_all);

  const BenchConfig config = ParseBenchConfig(TinyConfig(8, false), "tiny.json", "/");
  const StudyOptions options = scratch.Options("s", 3);
  SlurmOptions slurm;
  slurm.program = "/opt/evtraj/bin/evtraj";
  slurm.config_path = "/data/tiny.json";
  slurm.sbatch = sbatch.string();
  slurm.scancel = scancel.string();
  slurm.partition = "short";
  slurm.time_limit = "00:30:00";
  const StudyPlan plan = MakePlan(config, 3);
  const SlurmSubmission first = SubmitToSlurm(config, options, plan, slurm);
  ASSERT_EQ(first.jobs.size(), 4u);
  EXPECT_EQ(first.jobs[0].id, "101");
  EXPECT_EQ(first.jobs[3].id, "104");
  std::stringstream lines(ReadFile(log));
  std::string line;
  std::vector<std::string> calls;
  while (std::getline(lines, line)) calls.push_back(line);
  ASSERT_EQ(calls.size(), 4u);
  EXPECT_EQ(calls[0].rfind("--parsable --array=0-2 /", 0), 0u) << calls[0];
  EXPECT_NE(calls[1].find("--array=0 --dependency=afterok:101 "), std::string::npos) << calls[1];
  EXPECT_NE(calls[2].find("--array=0-3 --dependency=afterok:102 "), std::string::npos) << calls[2];
  EXPECT_NE(calls[3].find("--dependency=afterok:103 "), std::string::npos) << calls[3];
  const std::string data_script = ReadFile(first.script_dir / "data.sbatch");
  for (const char* s :
       {"#SBATCH --partition=short", "#SBATCH --time=00:30:00", "#SBATCH --cpus-per-task=1",
        "'/opt/evtraj/bin/evtraj' bench --config '/data/tiny.json'", "--shards 3 --job data",
        "--task \"${SLURM_ARRAY_TASK_ID:-0}\""})
    EXPECT_NE(data_script.find(s), std::string::npos) << s << "\n" << data_script;

  // Shards 0 and 2 finished, shard 1 failed: a resubmission runs shard 1 alone, then the rest,
  // after cancelling what the first submission left pending.
  RunPlanTask(config, options, "data", 0);
  RunPlanTask(config, options, "data", 2);
  const SlurmSubmission second = SubmitToSlurm(config, options, plan, slurm);
  ASSERT_EQ(second.jobs.size(), 4u);
  EXPECT_EQ(second.jobs[0].tasks, std::vector<int>{1});
  EXPECT_NE(ReadFile(log).find("--parsable --array=1 /"), std::string::npos);
  EXPECT_EQ(ReadFile(cancel_log), "--state=PENDING 101 102 103 104\n");

  // A failing sbatch is an error carrying its output.
  WriteFileAtomic(sbatch,
                  "#!/bin/sh\necho 'sbatch: error: invalid partition specified: short'\nexit 1\n");
  fs::permissions(sbatch, fs::perms::owner_all);
  try {
    SubmitToSlurm(config, options, plan, slurm);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("invalid partition"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evtraj::study
