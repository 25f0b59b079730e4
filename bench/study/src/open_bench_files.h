// The files of an export (open_bench.h) and what reading them back needs.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "evtraj/study/config.h"

namespace evtraj::study {

inline constexpr const char* kDatasetFile = "dataset.json";
inline constexpr const char* kReferenceFile = "reference.json";
// Version of the export layout, in dataset.json "format".
inline constexpr int kExportFormat = 1;

// dataset.json of the export in `dir` (an error when absent: not an export, or an incomplete one).
nlohmann::json ReadDatasetJson(const std::filesystem::path& dir);

// The statistics settings of the study that made the export (all the scorer reads of a config).
BenchConfig ScoringConfig(const nlohmann::json& dataset);

// Reads `dir`/`name` and checks it against its size and hash in dataset.json.
std::string ReadExportFile(const std::filesystem::path& dir, const nlohmann::json& dataset,
                           const std::string& name);

// Set `name` of dataset.json (an error listing the sets when absent).
const nlohmann::json& SetEntry(const nlohmann::json& dataset, const std::string& name,
                               const std::filesystem::path& dir);

// The figures of `submission` (ScoreJson) beside the paired comparisons against every reference
// predictor of set `set_name` ("<name> beats <reference>"), as ScoreSubmission returns them.
nlohmann::json ScoreAgainstReferences(const std::filesystem::path& dir,
                                      const nlohmann::json& dataset, const std::string& set_name,
                                      const std::string& name, nlohmann::json score);

}  // namespace evtraj::study
