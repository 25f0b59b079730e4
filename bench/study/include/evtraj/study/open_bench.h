// The open benchmark: a study run's exact windows exported for any predictor, and submissions
// scored with the study's own scorer (score.h) against the same reference predictors.
//
//   ExportRun       config + run label -> DIR: one file per window set (train, validation, test,
//                   recorded, recorded folds), the test trajectories' samples, the reference
//                   scores of our LSTM and baselines, their models, and dataset.json (config,
//                   seeds, split, the hash of every file)
//   ScoreSubmission DIR + predictions file -> figures, intervals, window types, paired verdicts
//   ScoreOnline     DIR + predictor command -> the same, replaying the samples one at a time over
//                   the predictor's stdin/stdout, with its latency per query
//
// File layouts are documented in docs/open_benchmark.md. Every bad file is an evtraj::Error
// naming the file, the field (member, column or line) and what was expected.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/learn/window.h"
#include "evtraj/study/config.h"

namespace evtraj::study {

struct ExportOptions {
  // Root of the stage cache the study used (default out/cache, as `evtraj bench`).
  std::filesystem::path cache_dir = "out/cache";
  // A run label of the study (e.g. "spatial_D2_in20_out45") or "main".
  std::string run = "main";
  std::filesystem::path out_dir;
  // "npz" (NumPy archives) or "csv".
  std::string format = "npz";
  // Also the reference scores of our LSTM (every training seed) and baselines on the test and
  // recorded sets, and the LSTM models (trains them if the study has not: slow at scale).
  bool reference = true;
  // Overrides the config's thread counts when > 0 (the files do not depend on them).
  int threads = 0;
  bool quiet = false;
  std::string program_version = "unknown";
};

// Writes the export and returns dataset.json's content. Throws evtraj::Error on an unknown run
// (listing the study's runs), an unknown format, or an output folder that holds another export.
nlohmann::json ExportRun(const BenchConfig& config, const ExportOptions& options);

// One exported window set read back (original units), with each window's id.
struct ExportedSet {
  std::string name;
  WindowSet windows;
  std::vector<int64_t> ids;
  // Each window's last input sample, as an index into its trajectory's exported samples.
  std::vector<int64_t> sample_index;
};
// Reads set `name` of the export in `dir`, checking its file against the hash in dataset.json.
ExportedSet LoadExportedSet(const std::filesystem::path& dir, const std::string& name);

// A submission: predictions [n][w_out][3] for the windows `ids`, in original units (x px, y px,
// time of arrival ms) once read.
struct Submission {
  std::vector<int64_t> ids;
  std::vector<double> predictions;
};
// Reads a submission file (.npz: window_id [n], predictions [n, w_out, 3], units; .csv: header
// window_id,k,x_px,y_px,toa_ms, or x_norm,y_norm,toa_norm for normalised values) for `set` and
// puts it in the set's window order. Errors for a missing, extra or repeated window id, a wrong
// shape, a non-finite value or an unknown units flag.
std::vector<double> ReadSubmission(const std::filesystem::path& path, const ExportedSet& set);

// Writes a submission for `set` (predictions in its window order, original units) as .npz or
// .csv by the extension of `path`, atomically.
void WriteSubmission(const std::filesystem::path& path, const ExportedSet& set,
                     const std::vector<double>& predictions);

// The submission (`predictions_path`, predictor `name`) on set `set_name` of export `dir`:
// {"set", "predictor", "windows", "score": ScoreJson, "comparisons": [paired tests of `name`
// beats each reference predictor, study verdicts]}.
nlohmann::json ScoreSubmission(const std::filesystem::path& dir, const std::string& set_name,
                               const std::filesystem::path& predictions_path,
                               const std::string& name);

struct OnlineOptions {
  // The predictor, run with /bin/sh -c.
  std::string command;
  // Seconds to wait for each reply before giving up (the predictor is then killed).
  double timeout_s = 30;
  bool quiet = false;
};
// Replays the samples of set `set_name` (test or recorded) to the predictor, one JSON line per
// sample, and scores its replies at the set's windows as ScoreSubmission does; adds "latency_us"
// (per query: count, mean, median, p90, p99, max) and "queries".
nlohmann::json ScoreOnline(const std::filesystem::path& dir, const std::string& set_name,
                           const std::string& name, const OnlineOptions& options);

// A score (ScoreSubmission / ScoreOnline) as a markdown table.
std::string ScoreMarkdown(const nlohmann::json& score);

}  // namespace evtraj::study
