#include "evtraj/study/score.h"

#include "aggregate.h"
#include "evtraj/core/learn/metrics.h"
#include "evtraj/core/learn/stats.h"
#include "stage_util.h"

namespace evtraj::study {

using json = nlohmann::json;

namespace {

json SumsJson(const ClusterSums& s) {
  return {{"ids", s.ids}, {"squared", s.squared}, {"points", s.points}};
}

}  // namespace

json ScoreJson(const BenchConfig& c, const WindowSet& set, const std::vector<double>& predictions) {
  const WindowErrors e = ComputeWindowErrors(set, predictions);
  const std::vector<int32_t> throws = ThrowOfWindows(set);
  json out = ErrorsToJson(AggregateErrors(e));
  out["stats"] =
      ErrorStatsToJson(SummarizeErrors(e, throws, ClassifyWindows(set), StudyBootstrap(c)));
  out["per_throw"] = {{"spatial", SumsJson(ClusterErrors(e, ErrorMetric::kSpatialPx, throws))},
                      {"temporal", SumsJson(ClusterErrors(e, ErrorMetric::kTemporalMs, throws))}};
  return out;
}

}  // namespace evtraj::study
