// End-point errors scored the way the peer (event-driven-robotics/end-point-prediction) reports
// them (issue 16): at every sample of a trajectory a method predicts the trajectory's end point
// (its last tracked point, x and y px) and the time left until it (ms); per trajectory the mean
// error over its points; over trajectories the median and p90; and the same split by elapsed
// fraction of the trajectory (fifths), because early predictions are what a robot needs.
//
// Fifths: the point at time t of a trajectory from t0 to t_end belongs to part
// min(floor(parts * (t - t0) / (t_end - t0)), parts - 1) (all points to part 0 when t_end == t0).
// A trajectory's part error is the mean over its points in that part; the summary's part error is
// the median over the trajectories that have points in it. This reproduces the figures of
// the peer's own predictions (tests/core/endpoint_metrics_test.cc).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "evtraj/core/track/track.h"

namespace evtraj {

// Parts the trajectory's duration is split into (the peer's fifths).
inline constexpr int kEndPointParts = 5;
// The peer scores the trajectories with at least this many points (69 of the 70 recorded ones).
inline constexpr size_t kEndPointMinPoints = 10;

// One end-point prediction, made at one sample from the samples so far.
struct EndPointPrediction {
  // False while the method cannot answer yet (too few samples); such a point is scored as if it
  // had predicted the current sample as the end point and 0 ms left, so every method is scored
  // on every point, as the peer is.
  bool valid = false;
  // Predicted end point, px (image coordinates of the trajectory).
  double x_px = 0;
  double y_px = 0;
  // Predicted time from this sample to the end point, ms.
  double time_left_ms = 0;
};

// The errors of one trajectory's predictions (one per point, in order).
struct EndPointTrajectoryScore {
  size_t points = 0;
  // Points with a valid prediction.
  size_t answered = 0;
  // Mean over points of the Euclidean distance to the true end point, px.
  double mean_error_px = 0;
  // Mean over points of |predicted - true time left|, ms.
  double mean_time_left_error_ms = 0;
  // The same means restricted to each part (fifth) of the trajectory; NaN for a part without
  // points.
  std::array<double, kEndPointParts> part_error_px{};
  std::array<double, kEndPointParts> part_time_left_error_ms{};
};

// Scores `predictions` (predictions[i] made at track[i]) against the track's last point. Throws
// evtraj::Error when the sizes differ, the track is empty or a valid prediction is not finite.
// Thread-safe (pure).
EndPointTrajectoryScore ScoreEndPointTrajectory(const Track& track,
                                                std::span<const EndPointPrediction> predictions);
// The same against an explicit end point (e.g. where the ground truth leaves the sensor); the
// fifths still span track.front() .. end.
EndPointTrajectoryScore ScoreEndPointTrajectory(const Track& track,
                                                std::span<const EndPointPrediction> predictions,
                                                const TrackPoint& end);

// Median and p90 over trajectories (numpy's linear quantiles, util/quantile.h).
struct EndPointSummary {
  size_t trajectories = 0;
  double median_error_px = 0;
  double p90_error_px = 0;
  double median_time_left_error_ms = 0;
  double p90_time_left_error_ms = 0;
  // Median over the trajectories with points in each part.
  std::array<double, kEndPointParts> part_median_error_px{};
  std::array<double, kEndPointParts> part_median_time_left_error_ms{};
};

// Summary of per-trajectory scores; throws evtraj::Error when `scores` is empty.
EndPointSummary SummarizeEndPointScores(std::span<const EndPointTrajectoryScore> scores);

// The peer's own predictions stored in columns 4-6 of a recorded file (recorded.h): c4 = minus the
// predicted time left (s), c5, c6 = predicted end x, y (px); one per line, all valid.
std::vector<EndPointPrediction> PeerEndPointPredictions(
    std::span<const std::array<double, 3>> c456);

}  // namespace evtraj
