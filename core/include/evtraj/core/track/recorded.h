// The real trajectories of ../shared/recorded/trajectories/ (event-driven-robotics/
// end-point-prediction): ATIS 304x240 tracker output, one text file per throw.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "evtraj/core/track/track.h"

namespace evtraj {

// Reads one file of lines "dt , x , y , c4 , c5 , c6": dt in seconds since the previous line
// (the first since the start), x, y in px. t_us is the cumulative sum of dt rounded to µs (so
// rounding does not drift); c4..c6 (the source project's own predictions) are ignored. Errors
// name the file and the line and say what was expected. `peer` (if given) receives c4..c6 of each
// line, to score the source project's predictions (learn/endpoint_metrics.h), never to train.
Track ReadRecordedTrajectory(const std::filesystem::path& path,
                             std::vector<std::array<double, 3>>* peer = nullptr);

// Every *.txt file of `dir`, sorted by file name; `names` (if given) receives the file stems,
// `peer` (if given) each file's c4..c6.
std::vector<Track> ReadRecordedTrajectories(
    const std::filesystem::path& dir, std::vector<std::string>* names = nullptr,
    std::vector<std::vector<std::array<double, 3>>>* peer = nullptr);

}  // namespace evtraj
