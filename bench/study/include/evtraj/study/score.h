// The study's scorer: one predictor's figures on one window set, as every stage and
// `evtraj score` report them, so a submission scored outside the study is comparable with
// results.json figure for figure.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "evtraj/core/learn/window.h"
#include "evtraj/study/config.h"

namespace evtraj::study {

// `predictions` [set.size()][w_out][3] (x px, y px, time of arrival ms; original units) scored
// against `set` (original units): the four RMSEs (metrics.h), "stats" (bootstrap intervals over
// throws and the split by window type, config.statistics) and "per_throw" (per-throw squared-
// error sums of the spatial and temporal errors, for paired comparisons). Throws evtraj::Error
// on a size mismatch.
nlohmann::json ScoreJson(const BenchConfig& config, const WindowSet& set,
                         const std::vector<double>& predictions);

}  // namespace evtraj::study
