// The fidelity table of a study report (and of `evtraj calibrate --compare-tracks`):
// per-trajectory statistics (track_fidelity.h) of synthetic tracker output against recorded
// trajectories, raw and after spatial sampling at D px in both placements, each with quantiles
// and a two-sample Kolmogorov–Smirnov test (core/util/ks_test.h).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/track/track.h"

namespace evtraj {

// One row: {"statistic", "unit", "synthetic", "recorded" ({"n", "median", "p10", "p90"}, or
// {"n": 0}), "ks_statistic", "ks_p"} and, when both samples exist and KS p < 0.05,
// "missing": `if_different` (the physical effect to look at). Non-finite values are ignored.
nlohmann::json FidelityRow(const std::string& name, const std::string& unit,
                           const std::vector<double>& synthetic,
                           const std::vector<double>& recorded, const std::string& if_different);

// {"rows": [...], "synthetic_trajectories", "recorded_trajectories"}: duration, bounces seen,
// bounce line, gravity per arc, apex ratio, jitter, raw rate and spacing, the longest pause
// between two tracker outputs, and spacing, spacing CV
// and rate after spatial sampling at `d_px` (crossing and first-past). Tracks with fewer than 10
// points are left out. Thread-safe (pure).
nlohmann::json FidelityTableJson(const std::vector<Track>& synthetic,
                                 const std::vector<Track>& recorded, double d_px);

}  // namespace evtraj
