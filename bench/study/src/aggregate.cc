#include "aggregate.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "evtraj/core/util/error.h"

namespace evtraj::study {

using json = nlohmann::json;

namespace {

const char* kMetrics[] = {"spatial_rmse_px", "temporal_rmse_ms", "final_spatial_rmse_px",
                          "final_temporal_rmse_ms"};

// `s` restricted to the throws in `ids`.
ClusterSums Restrict(const ClusterSums& s, const std::vector<int32_t>& ids) {
  ClusterSums out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (!std::binary_search(ids.begin(), ids.end(), s.ids[i])) continue;
    out.ids.push_back(s.ids[i]);
    out.squared.push_back(s.squared[i]);
    out.points.push_back(s.points[i]);
  }
  return out;
}

// On the same throws (same order): on how many A's RMSE is lower, and the median of A / B.
json PerThrowDirection(const ClusterSums& a, const ClusterSums& b) {
  int better = 0;
  std::vector<double> ratios;
  for (size_t i = 0; i < a.size(); ++i) {
    const double ea = std::sqrt(a.squared[i] / a.points[i]);
    const double eb = std::sqrt(b.squared[i] / b.points[i]);
    if (ea < eb) ++better;
    if (eb > 0) ratios.push_back(ea / eb);
  }
  std::sort(ratios.begin(), ratios.end());
  const size_t n = ratios.size();
  const double median =
      n == 0 ? NAN : (n % 2 ? ratios[n / 2] : 0.5 * (ratios[n / 2 - 1] + ratios[n / 2]));
  return {{"a_better", better}, {"throws", a.size()}, {"median_ratio", median}};
}

}  // namespace

BootstrapOptions StudyBootstrap(const BenchConfig& c) {
  BootstrapOptions b;
  b.resamples = c.statistics.resamples;
  b.level = c.statistics.level;
  b.seed = c.statistics.seed;
  return b;
}

ClusterSums SumsFromJson(const json& j) {
  ClusterSums s;
  s.ids = j.at("ids").get<std::vector<int32_t>>();
  s.squared = j.at("squared").get<std::vector<double>>();
  s.points = j.at("points").get<std::vector<double>>();
  EVTRAJ_CHECK(s.ids.size() == s.squared.size() && s.ids.size() == s.points.size(),
               "per-throw sums: ids, squared and points differ in length");
  return s;
}

ClusterSums PoolSums(const std::vector<ClusterSums>& parts) {
  std::map<int32_t, std::pair<double, double>> by_throw;
  for (const ClusterSums& p : parts) {
    for (size_t i = 0; i < p.size(); ++i) {
      by_throw[p.ids[i]].first += p.squared[i];
      by_throw[p.ids[i]].second += p.points[i];
    }
  }
  ClusterSums out;
  for (const auto& [id, sp] : by_throw) {
    out.ids.push_back(id);
    out.squared.push_back(sp.first);
    out.points.push_back(sp.second);
  }
  return out;
}

json CombineScores(const std::vector<json>& scores, const BenchConfig& c) {
  EVTRAJ_CHECK(!scores.empty(), "CombineScores: no scores");
  json out = scores.front();
  out.erase("per_throw");
  json over = json::object();
  for (const char* m : kMetrics) {
    std::vector<double> values;
    for (const json& s : scores) values.push_back(s.at(m).get<double>());
    const SeedSummary summary = SummarizeSeeds(values);
    over[m] = SeedSummaryToJson(summary);
    out[m] = summary.mean;
  }
  out["over"] = over;
  out["evaluations"] = scores.size();
  json pooled = json::object();
  json per_throw = json::object();
  for (const char* metric : {"spatial", "temporal"}) {
    std::vector<ClusterSums> parts;
    for (const json& s : scores) parts.push_back(SumsFromJson(s.at("per_throw").at(metric)));
    const ClusterSums p = PoolSums(parts);
    pooled[metric] = IntervalToJson(BootstrapRmse(p, StudyBootstrap(c)));
    per_throw[metric] = {{"ids", p.ids}, {"squared", p.squared}, {"points", p.points}};
  }
  out["pooled"] = pooled;
  out["per_throw"] = per_throw;
  return out;
}

json Compare(const std::string& name, const std::string& a_name, const json& a_score,
             const std::string& b_name, const json& b_score, const BenchConfig& c,
             const std::vector<int32_t>* only) {
  ClusterSums a = SumsFromJson(a_score.at("per_throw").at("spatial"));
  ClusterSums b = SumsFromJson(b_score.at("per_throw").at("spatial"));
  std::vector<int32_t> common;
  std::set_intersection(a.ids.begin(), a.ids.end(), b.ids.begin(), b.ids.end(),
                        std::back_inserter(common));
  if (only) {
    std::vector<int32_t> kept, sorted_only = *only;
    std::sort(sorted_only.begin(), sorted_only.end());
    std::set_intersection(common.begin(), common.end(), sorted_only.begin(), sorted_only.end(),
                          std::back_inserter(kept));
    common = std::move(kept);
  }
  json out = {{"name", name},
              {"a", a_name},
              {"b", b_name},
              {"metric", "spatial_rmse_px"},
              {"claim", a_name + " beats " + b_name},
              {"throws", common.size()}};
  if (common.size() < 2) {
    out["verdict"] = VerdictName(Verdict::kNotResolved);
    out["note"] = "fewer than 2 common test throws";
    return out;
  }
  const ClusterSums ra = Restrict(a, common), rb = Restrict(b, common);
  const PairedComparison cmp = ComparePaired(ra, rb, StudyBootstrap(c));
  out["comparison"] = ComparisonToJson(cmp, c.statistics.alpha, false);
  // each side's own pooled RMSE over these throws: a subset (the holdout) has no row elsewhere
  out["pooled_rmse_px"] = {{"a", ra.Rmse()}, {"b", rb.Rmse()}};
  // the per-throw view beside the pooled one: a few throws with large errors can decide the
  // pooled RMSE against what most throws show (the Wilcoxon test's side)
  out["per_throw"] = PerThrowDirection(ra, rb);
  out["verdict"] = VerdictName(JudgeBetter(cmp, c.statistics.alpha));
  return out;
}

}  // namespace evtraj::study
