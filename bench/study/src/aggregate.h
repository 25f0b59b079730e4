// Figures over seeds and folds, and the paper's comparisons as paired tests (core/learn/stats.h):
// what the driver computes from the stages' per-throw error sums before the report formats it.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/learn/stats.h"
#include "evtraj/study/config.h"

namespace evtraj::study {

// The bootstrap of the study's intervals and paired tests (config.statistics).
BootstrapOptions StudyBootstrap(const BenchConfig& config);

// Per-throw sums ("per_throw"/<metric> of a score) back from JSON.
ClusterSums SumsFromJson(const nlohmann::json& j);
// The sums of several evaluations of the same predictor: over seeds on the same throws (summed
// per throw: the seed-averaged error of each throw) or over folds on disjoint throws (united).
ClusterSums PoolSums(const std::vector<ClusterSums>& parts);

// Scores of one predictor in several evaluations (seeds or folds) -> one score: the mean ± std
// over them of each figure ("over": {"<metric>": SeedSummaryToJson}), the pooled per-throw sums
// and their bootstrap interval ("pooled": {"<metric>": interval}), the per-window-type errors of
// the first, and the mean of each figure in the usual fields (spatial_rmse_px, ...).
nlohmann::json CombineScores(const std::vector<nlohmann::json>& scores, const BenchConfig& config);

// A paired comparison "a beats b" on the throws both were tested on (and, if `only` is given,
// are in it: per-throw ids), with its verdict.
nlohmann::json Compare(const std::string& name, const std::string& a_name,
                       const nlohmann::json& a_score, const std::string& b_name,
                       const nlohmann::json& b_score, const BenchConfig& config,
                       const std::vector<int32_t>* only = nullptr);

}  // namespace evtraj::study
