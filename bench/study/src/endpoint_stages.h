// End-point prediction in the study (issue 16): the direct model, the seq2seq rollout and the
// ballistic baseline, trained on synthetic, on recorded and on both, scored the way the peer
// reports (core/learn/endpoint_metrics.h) on the synthetic test throws and on the recorded
// throws with the study's k-fold by throw, the peer's own predictions beside them.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "evtraj/study/study_results.h"
#include "stages.h"

namespace evtraj::study {

// results["endpoint"]: per method the summary over throws (median / p90 px, time-left ms, fifths),
// the error by time to go, and the spatial-vs-fixed comparison. Runs the cached stages
// endpoint_synthetic and endpoint_recorded (one per fold); `synthetic_run` is the main run's
// first training (its model is rolled out), `throws` the tracker output with its ground truth.
nlohmann::json EndPointStudy(const StageContext& context, const StageOutput& tracked,
                             const std::vector<TrackedThrow>& throws,
                             const std::string& recorded_hash, const RunWindows& main,
                             const StageOutput& synthetic_run, nlohmann::json* timings);

// The report's end-point section (tables) and its plots (error vs time to go), when the study
// has one (results.endpoint not null: the JSON EndPointStudy returned).
void EndPointMarkdown(const BenchConfig& config, const StudyResults& results,
                      std::ostringstream& md);
void EndPointPlots(const StudyResults& results, const std::filesystem::path& results_dir);

}  // namespace evtraj::study
