// Which recorded throws the synthetic-only model loses on (issue 13). A fidelity row that fails
// its KS test says the synthetic tracks differ from the recorded ones in that statistic; it does
// not say that the difference costs the models trained on them anything. This table asks the
// throws: over the recorded throws, the rank correlation of each per-throw statistic (and of its
// distance from the synthetic tracks' median) with log(A / B), A and B two models' spatial RMSE
// on the throw (the study: synthetic-only over recorded-only, both out of fold). A mismatch that
// costs transfer shows as throws far from the synthetic median losing more; one that does not,
// as no association however low its KS p.
//
// Statistics: Spearman's rho (average ranks for ties), its percentile bootstrap interval over
// throws, a two-sided permutation p, and Holm's adjustment of the p over the table (about 30
// tests: some unadjusted p < 0.05 are expected by chance). Seeded: deterministic.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/core/track/track.h"

namespace evtraj::study {

struct ThrowExcessOptions {
  // Bootstrap and permutation resamples, the interval's level, their seed and the level of the
  // verdict. Defaults 2000, 0.95, 1, 0.05 (a study passes its config.statistics).
  int resamples = 2000;
  double level = 0.95;
  uint64_t seed = 1;
  double alpha = 0.05;
  // Tracks with fewer points are left out, as in the fidelity table. Default 10.
  int min_points = 10;

  // Throws evtraj::Error naming the bad field.
  void Validate() const;
};

// Spearman's rank correlation of paired samples (ties get their average rank). Pairs with a
// non-finite member are dropped; NaN with fewer than 3 pairs or a constant side.
double SpearmanRho(const std::vector<double>& x, const std::vector<double>& y);

struct RankAssociation {
  size_t n = 0;  // finite pairs
  double rho = 0, ci_low = 0, ci_high = 0;
  // Two-sided permutation p: (1 + #{|rho of y permuted| >= |rho|}) / (1 + resamples).
  double p = 0;
};

// rho with its interval and p; `rng_seed` seeds both resamplings. All NaN below 3 pairs or with a
// constant side (no test: left out of a Holm family).
RankAssociation AssociateRanks(const std::vector<double>& x, const std::vector<double>& y,
                               const ThrowExcessOptions& options, uint64_t rng_seed);

// Holm's step-down adjustment of a family of p values (same order; NaN stays NaN, not counted).
std::vector<double> HolmAdjust(const std::vector<double>& p);

// One per-throw statistic: its name, unit and one value per track (NaN where the track has none;
// a per-arc statistic gives the median of the track's arcs).
struct ThrowStatistic {
  std::string name;
  std::string unit;
  std::vector<double> values;
};

// The table's statistics of each track (fidelity rows reduced to one value per throw, and what
// kind of throw it is: its start, its highest point, its image speed). Thread-safe (pure).
std::vector<ThrowStatistic> ThrowStatistics(const std::vector<Track>& tracks,
                                            const ThrowExcessOptions& options = {});

// The table. `excess[i]` is log(A / B) of recorded track i (NaN: not scored). {"a", "b",
// "throws", "rows": [{"statistic", "unit", "throws", "synthetic_median", "value": association,
// "distance": association}, ...]}, each association {"rho", "ci_low", "ci_high", "p", "p_holm",
// "associated" (p_holm < alpha)}. Deterministic for options.seed.
nlohmann::json ExcessByThrowJson(const std::vector<Track>& synthetic,
                                 const std::vector<Track>& recorded,
                                 const std::vector<double>& excess, const std::string& a,
                                 const std::string& b, const ThrowExcessOptions& options = {});

// log(A / B) per recorded throw from two scores' per-throw spatial sums (sim_to_real rows), for
// `throws` recorded tracks: NaN where either has no error for the throw or B's is 0.
std::vector<double> LogRatioPerThrow(const nlohmann::json& a_score, const nlohmann::json& b_score,
                                     size_t throws);

}  // namespace evtraj::study
