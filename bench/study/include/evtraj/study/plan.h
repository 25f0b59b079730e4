// A study as a job graph, for a cluster (Slurm, slurm.h) or for this machine's cores:
//   data      N tasks: throws i % N == k simulated, emulated and tracked (one shard each)
//   collect   1 task:  the shards linked into the track stage, tracker errors over all throws
//   train     M tasks: one training + evaluation per run of the sweep (main, Fig. 4, Fig. 5a)
//                      and training seed
// (data, collect and train once per data set of dataset.seeds: data task i is shard i % N of
// data set i / N),
//   aggregate 1 task:  sim-to-real, rates, report and plots into results/<config>/
// each job starting when the previous one has succeeded. Every task writes only its own stage
// directory of the cache, so tasks of a job run concurrently, a finished task is never redone and
// the results equal a single-process run of the same config (the same files, the same figures).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/study/config.h"
#include "evtraj/study/study.h"

namespace evtraj::study {

struct PlanJob {
  std::string name;
  // What each array task does, for --plan and --status.
  std::vector<std::string> tasks;
  // Jobs that must have succeeded before this one starts.
  std::vector<std::string> after;
};

struct StudyPlan {
  std::string config_name;
  int shards = 1;
  std::vector<PlanJob> jobs;
  const PlanJob& Job(const std::string& name) const;
};

// The plan of `config` with `shards` data shards (>= 1; at most the throw count).
StudyPlan MakePlan(const BenchConfig& config, int shards);
// The graph as text (`evtraj bench --plan`) and as JSON.
std::string FormatPlan(const StudyPlan& plan);
nlohmann::json PlanToJson(const StudyPlan& plan);

// Runs task `task` of job `job` (what a Slurm array task runs: `evtraj bench --job J --task K`).
// options.shards must be the plan's. Throws evtraj::Error on an unknown job, a task out of range
// or a missing input (naming the job to run first).
void RunPlanTask(const BenchConfig& config, const StudyOptions& options, const std::string& job,
                 int task);
// Whether a task's outputs are complete in the cache (the aggregate task: never, it is cheap).
bool PlanTaskComplete(const BenchConfig& config, const StudyOptions& options,
                      const std::string& job, int task);

// The whole plan on this machine: the tasks of each job `parallel` at a time, each with one
// thread, with a progress line per job on stderr. Returns results.json's content.
nlohmann::json RunPlanLocally(const BenchConfig& config, const StudyOptions& options, int parallel);

// Progress of the plan from the files already written (`evtraj bench --status`).
std::string FormatPlanStatus(const BenchConfig& config, const StudyOptions& options);

}  // namespace evtraj::study
