#include "evtraj/study/compare_rows.h"

#include <algorithm>
#include <fstream>
#include <map>

#include "aggregate.h"
#include "evtraj/core/util/error.h"
#include "evtraj/study/config.h"

namespace evtraj::study {

namespace fs = std::filesystem;
using json = nlohmann::json;

json ScoreAt(const fs::path& path, const std::string& pointer) {
  std::ifstream in(path);
  EVTRAJ_CHECK(in, path.string(), ": cannot read the results file");
  json results;
  try {
    results = json::parse(in);
  } catch (const json::exception& e) {
    Fail(path.string(), ": not valid JSON (", e.what(), ")");
  }
  json::json_pointer where;
  try {
    where = json::json_pointer(pointer);
  } catch (const json::exception& e) {
    Fail("'", pointer, "': not a JSON pointer (", e.what(), "); expected e.g. /sim_to_real/",
         "trained_on_recorded");
  }
  EVTRAJ_CHECK(results.contains(where), path.string(), ": no entry at ", pointer);
  const json& score = results.at(where);
  const bool has_sums = score.is_object() && score.contains("per_throw") &&
                        score["per_throw"].is_object() && score["per_throw"].contains("spatial");
  EVTRAJ_CHECK(has_sums, path.string(), ": ", pointer,
               " is no score (expected an object with per_throw.spatial, as the sim_to_real rows",
               " and the runs' recorded.lstm have)");
  return score;
}

json JoinScores(const std::vector<json>& scores, const std::vector<std::vector<int32_t>>& lists) {
  EVTRAJ_CHECK(scores.size() == lists.size() && !scores.empty(),
               "JoinScores: one list of throws per score (", scores.size(), " scores, ",
               lists.size(), " lists)");
  std::map<int32_t, std::pair<double, double>> joined;  // id -> squared, points
  for (size_t k = 0; k < scores.size(); ++k) {
    const ClusterSums s = SumsFromJson(scores[k].at("per_throw").at("spatial"));
    for (int32_t id : lists[k]) {
      const auto it = std::find(s.ids.begin(), s.ids.end(), id);
      if (it == s.ids.end()) continue;
      const size_t i = static_cast<size_t>(it - s.ids.begin());
      EVTRAJ_CHECK(joined.emplace(id, std::make_pair(s.squared[i], s.points[i])).second,
                   "JoinScores: throw ", id, " is listed for two scores");
    }
  }
  json ids = json::array(), squared = json::array(), points = json::array();
  for (const auto& [id, sums] : joined) {
    ids.push_back(id);
    squared.push_back(sums.first);
    points.push_back(sums.second);
  }
  return {{"per_throw", {{"spatial", {{"ids", ids}, {"squared", squared}, {"points", points}}}}}};
}

json CompareScores(const std::string& a_name, const json& a_score, const std::string& b_name,
                   const json& b_score, const std::vector<int32_t>* only) {
  return Compare(a_name + " vs " + b_name, a_name, a_score, b_name, b_score, BenchConfig{}, only);
}

}  // namespace evtraj::study
