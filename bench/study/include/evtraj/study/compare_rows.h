// Paired comparisons of two predictors' per-throw errors taken from results files, on all the
// throws both were scored on or on a listed subset: the study's own comparison (aggregate.h),
// for rows of different studies (e.g. a model trained on a scene calibrated without a block of
// recorded throws against the recorded-only k-fold of another study).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "evtraj/study/recorded_lists.h"

namespace evtraj::study {

// The score object at `pointer` (a JSON pointer such as /sim_to_real/trained_on_recorded) of the
// results file `path`; an error names the file and the pointer when it is absent or carries no
// per_throw spatial sums.
nlohmann::json ScoreAt(const std::filesystem::path& path, const std::string& pointer);

// One score made of several, each kept on its own throws (`lists[k]` for `scores[k]`): e.g. the
// blocks of a calibration by blocks, each scored by the model of the scene that never saw it.
// Listed throws a score does not hold are left out; a throw in two lists is an error.
nlohmann::json JoinScores(const std::vector<nlohmann::json>& scores,
                          const std::vector<std::vector<int32_t>>& lists);

// "a beats b" over the throws both scores hold (and, if given, in `only`), with the default
// statistics of a bench config (bootstrap resamples, level, seed, alpha); adds each side's
// pooled RMSE over those throws.
nlohmann::json CompareScores(const std::string& a_name, const nlohmann::json& a_score,
                             const std::string& b_name, const nlohmann::json& b_score,
                             const std::vector<int32_t>* only = nullptr);

}  // namespace evtraj::study
