// A study score as results.json holds it, for tests of the comparisons (aggregate.h,
// compare_rows.h): throw i has RMSE errors[i] over 10 points, spatial and temporal alike.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

namespace evtraj::study {

inline nlohmann::json ScoreOf(const std::vector<double>& errors) {
  nlohmann::json ids = nlohmann::json::array(), squared = nlohmann::json::array(),
                 points = nlohmann::json::array();
  for (size_t i = 0; i < errors.size(); ++i) {
    ids.push_back(static_cast<int>(i));
    squared.push_back(errors[i] * errors[i] * 10);
    points.push_back(10.0);
  }
  const nlohmann::json sums = {{"ids", ids}, {"squared", squared}, {"points", points}};
  return {{"per_throw", {{"spatial", sums}, {"temporal", sums}}}};
}

}  // namespace evtraj::study
