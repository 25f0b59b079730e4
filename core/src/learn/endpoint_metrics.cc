#include "evtraj/core/learn/endpoint_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/quantile.h"

namespace evtraj {

EndPointTrajectoryScore ScoreEndPointTrajectory(const Track& track,
                                                std::span<const EndPointPrediction> predictions) {
  EVTRAJ_CHECK(!track.empty(), "ScoreEndPointTrajectory: empty trajectory");
  return ScoreEndPointTrajectory(track, predictions, track.back());
}

EndPointTrajectoryScore ScoreEndPointTrajectory(const Track& track,
                                                std::span<const EndPointPrediction> predictions,
                                                const TrackPoint& end) {
  EVTRAJ_CHECK(!track.empty(), "ScoreEndPointTrajectory: empty trajectory");
  EVTRAJ_CHECK(predictions.size() == track.size(), "ScoreEndPointTrajectory: ", predictions.size(),
               " predictions for a trajectory of ", track.size(),
               " points; expected one per point");
  const int64_t t0 = track.front().t_us;
  const double span_us = static_cast<double>(end.t_us - t0);
  EndPointTrajectoryScore score;
  score.points = track.size();
  std::array<double, kEndPointParts> part_px{}, part_ms{};
  std::array<size_t, kEndPointParts> part_n{};
  double sum_px = 0, sum_ms = 0;
  for (size_t i = 0; i < track.size(); ++i) {
    const TrackPoint& p = track[i];
    const EndPointPrediction& q = predictions[i];
    double x = p.u_px, y = p.v_px, left_ms = 0;
    if (q.valid) {
      EVTRAJ_CHECK(std::isfinite(q.x_px) && std::isfinite(q.y_px) && std::isfinite(q.time_left_ms),
                   "ScoreEndPointTrajectory: prediction ", i, " is not finite (", q.x_px, ", ",
                   q.y_px, ", ", q.time_left_ms, " ms)");
      x = q.x_px;
      y = q.y_px;
      left_ms = q.time_left_ms;
      ++score.answered;
    }
    const double err_px = std::hypot(x - end.u_px, y - end.v_px);
    const double err_ms = std::abs(left_ms - static_cast<double>(end.t_us - p.t_us) * 1e-3);
    sum_px += err_px;
    sum_ms += err_ms;
    int part = 0;
    if (span_us > 0) {
      part =
          static_cast<int>(std::floor(kEndPointParts * static_cast<double>(p.t_us - t0) / span_us));
      part = std::clamp(part, 0, kEndPointParts - 1);
    }
    part_px[part] += err_px;
    part_ms[part] += err_ms;
    ++part_n[part];
  }
  const double n = static_cast<double>(track.size());
  score.mean_error_px = sum_px / n;
  score.mean_time_left_error_ms = sum_ms / n;
  for (int k = 0; k < kEndPointParts; ++k) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    score.part_error_px[k] = part_n[k] ? part_px[k] / part_n[k] : nan;
    score.part_time_left_error_ms[k] = part_n[k] ? part_ms[k] / part_n[k] : nan;
  }
  return score;
}

EndPointSummary SummarizeEndPointScores(std::span<const EndPointTrajectoryScore> scores) {
  EVTRAJ_CHECK(!scores.empty(), "SummarizeEndPointScores: no trajectories");
  EndPointSummary s;
  s.trajectories = scores.size();
  std::vector<double> px, ms;
  for (const auto& t : scores) {
    px.push_back(t.mean_error_px);
    ms.push_back(t.mean_time_left_error_ms);
  }
  const double qs[2] = {0.5, 0.9};
  const auto qpx = Quantiles(px, qs), qms = Quantiles(ms, qs);
  s.median_error_px = qpx[0];
  s.p90_error_px = qpx[1];
  s.median_time_left_error_ms = qms[0];
  s.p90_time_left_error_ms = qms[1];
  for (int k = 0; k < kEndPointParts; ++k) {
    std::vector<double> ppx, pms;
    for (const auto& t : scores) {
      if (std::isnan(t.part_error_px[k])) continue;
      ppx.push_back(t.part_error_px[k]);
      pms.push_back(t.part_time_left_error_ms[k]);
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.part_median_error_px[k] = ppx.empty() ? nan : Median(ppx);
    s.part_median_time_left_error_ms[k] = pms.empty() ? nan : Median(pms);
  }
  return s;
}

std::vector<EndPointPrediction> PeerEndPointPredictions(
    std::span<const std::array<double, 3>> c456) {
  std::vector<EndPointPrediction> out;
  out.reserve(c456.size());
  // the source project's plotting draws the predicted end time as t - c4: time left = -c4 s.
  for (const auto& c : c456) out.push_back({true, c[1], c[2], -c[0] * 1e3});
  return out;
}

}  // namespace evtraj
