// The human side of a study's results: report.md (tables beside the paper's figures) and the PNG
// plots of Table 1, Fig. 3, Fig. 4a/b and Fig. 5a/b.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "evtraj/core/learn/window.h"
#include "evtraj/core/track/track.h"
#include "evtraj/study/config.h"
#include "evtraj/study/study_results.h"

namespace evtraj::study {

// What the plots draw beyond results.json, computed by the study driver (the report computes
// nothing: it formats).
struct ReportInputs {
  // The tracker output per throw and the recorded trajectories (may be empty): the overlay.
  std::vector<Track> tracks;
  std::vector<Track> recorded;
  // Fig. 5b: the first test trajectory of the main run, raw and sampled at each D.
  Track rate_track;
  std::vector<std::pair<double, Track>> rate_sampled;
  // Fig. 3: that trajectory as the main run samples it, its windows (original units) and the
  // main model's predictions [n][w_out][3].
  Track query_track;
  WindowSet query_windows;
  std::vector<double> query_predictions;
};

// `results`: results.json's content, typed (ParseStudyResults).
void WriteReport(const BenchConfig& config, const StudyResults& results, const ReportInputs& inputs,
                 const std::filesystem::path& results_dir);

}  // namespace evtraj::study
