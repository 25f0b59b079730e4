// Online end-point predictors (issue 16): after each new tracker sample, where the trajectory will
// end (its last tracked point, px) and how long until then (ms), from the samples so far. Three
// methods behind one per-sample interface, like AsyncPredictor's:
//   - BallisticEndPointPredictor: the ballistic-with-bounce baseline (baselines.h) extrapolated
//     until its path leaves the view;
//   - RolloutEndPointPredictor: the seq2seq LSTM's w_out points, fed back window by window (its
//     own predictions as the next window's input) until the predicted path leaves the view;
//   - DirectEndPointPredictor: the model trained for the end point itself (endpoint_model.h).
// Each answers from a few samples on; before that Push returns an invalid prediction (scored as
// the current sample, endpoint_metrics.h). One thread per predictor; no state is shared.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "evtraj/core/events/event.h"
#include "evtraj/core/learn/async_predictor.h"
#include "evtraj/core/learn/baselines.h"
#include "evtraj/core/learn/endpoint_metrics.h"
#include "evtraj/core/learn/endpoint_model.h"
#include "evtraj/core/learn/seq2seq_model.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track.h"

namespace evtraj {

// The view a predicted path ends in: it ends where it first leaves this box (image px, bounds
// inside). The recorded tracker loses the ball a few px before the sensor's edge, so the box is
// the sensor inset by a margin (EstimateEndRegion) rather than the sensor itself.
struct EndPointRegion {
  double x_min_px = 0;
  double x_max_px = kAtisWidthPx - 1;
  double y_min_px = 0;
  double y_max_px = kAtisHeightPx - 1;

  bool Contains(double x_px, double y_px) const {
    return x_px >= x_min_px && x_px <= x_max_px && y_px >= y_min_px && y_px <= y_max_px;
  }
  // Throws evtraj::Error unless min < max on both axes (all finite).
  void Validate() const;
};

// The sensor (width x height px) inset on every side by the median over `tracks` of the distance
// from the last point to the nearest sensor edge: where, on these data, the tracker loses the
// ball. Computed on training tracks only. Throws evtraj::Error when `tracks` is empty.
EndPointRegion EstimateEndRegion(const std::vector<Track>& tracks, int width_px = kAtisWidthPx,
                                 int height_px = kAtisHeightPx);

// Where a predicted path leaves `region`: the path starts at the current sample (x0, y0, 0 ms)
// and continues through points[k] = (x px, y px, time of arrival ms from now). The end point is
// the crossing of the region's boundary, linear between the last point inside and the first
// outside (in space and time); when the current sample is already outside, the sample itself at
// 0 ms; when the path never leaves, its last point (exited = false).
struct PathEnd {
  bool exited = false;
  double x_px = 0;
  double y_px = 0;
  double toa_ms = 0;
};
PathEnd FindPathEnd(const EndPointRegion& region, double x0_px, double y0_px,
                    std::span<const double> points_xyt);

class EndPointPredictor {
 public:
  virtual ~EndPointPredictor() = default;
  // Adds a tracker sample (times must not decrease; throws evtraj::Error otherwise) and returns
  // the end-point prediction made from all samples so far.
  virtual EndPointPrediction Push(int64_t t_us, double x_px, double y_px) = 0;
  // Forgets all samples (a new trajectory).
  virtual void Reset() = 0;
};

// Resets `predictor` and pushes every point of `track`: one prediction per point.
std::vector<EndPointPrediction> PredictAlongTrack(EndPointPredictor& predictor, const Track& track);

// The online answer at every tracker point of `raw` when the predictor only sees the samples
// `sampler` releases (spatial or fixed-rate): at raw point i, the prediction made at the newest
// sample released by then, its time left reduced by the time elapsed since that sample (not
// below 0); invalid before the first answer. Scores every sampling on the same points as the
// peer, which predicts at every tracker point. Resets both.
std::vector<EndPointPrediction> PredictAtTrackerPoints(EndPointPredictor& predictor,
                                                       Sampler& sampler, const Track& raw);

struct BallisticEndPointOptions {
  // The fit (restitution, table line, gravity, ...), as estimated on training windows.
  BallisticOptions ballistic;
  // Most recent samples the fit sees (the seq2seq model's w_in by default, 20); it answers once
  // ballistic.min_fit_samples + 1 have arrived.
  int w_in = 20;
  // Predicted samples searched for the exit (default 1000, > 2 s at the recorded ~2 px spacing).
  int horizon_samples = 1000;
  EndPointRegion region;

  void Validate() const;
};

class BallisticEndPointPredictor final : public EndPointPredictor {
 public:
  explicit BallisticEndPointPredictor(const BallisticEndPointOptions& options);
  EndPointPrediction Push(int64_t t_us, double x_px, double y_px) override;
  void Reset() override { recent_.clear(); }

 private:
  BallisticEndPointOptions options_;
  std::vector<TrackPoint> recent_;  // the last w_in + 1 samples, oldest first
  WindowSet window_;                // one window, reused
};

struct RolloutEndPointOptions {
  EndPointRegion region;
  // Windows of w_out points rolled out at most (default 20); the path's last point is the end
  // point when it has not left the region by then.
  int max_windows = 20;

  void Validate() const;
};

// Answers once the model's w_in + 1 samples have arrived. Each query runs the network once per
// rolled-out window (stopping at the first that leaves the region); nothing is allocated after
// construction.
class RolloutEndPointPredictor final : public EndPointPredictor {
 public:
  RolloutEndPointPredictor(const Seq2SeqModel& model, const RolloutEndPointOptions& options);
  EndPointPrediction Push(int64_t t_us, double x_px, double y_px) override;
  void Reset() override;
  // Windows rolled out by the last Push (0 when it did not answer), for statistics.
  int last_windows() const { return last_windows_; }

 private:
  RolloutEndPointOptions options_;
  AsyncPredictor online_;
  AsyncPredictor rollout_;
  int w_in_;
  int w_out_;
  std::vector<TrackPoint> path_;  // samples then predicted points, absolute times
  std::vector<double> xyt_;       // predicted points relative to now, for FindPathEnd
  size_t count_ = 0;              // real samples in path_ (the last w_in + 1)
  int last_windows_ = 0;
};

// Answers from the first sample on (EndPointInput pads the start); one encoder pass per query as
// float matrix-vector products (equal to PredictEndPoints to float rounding), nothing allocated
// after construction.
class DirectEndPointPredictor final : public EndPointPredictor {
 public:
  explicit DirectEndPointPredictor(const EndPointModel& model);
  EndPointPrediction Push(int64_t t_us, double x_px, double y_px) override;
  void Reset() override { count_ = 0; }

 private:
  EndPointModel model_;
  // parameters as column-major float matrices; b = b_ih + b_hh.
  Eigen::MatrixXf w_ih_, w_hh_, w_head_;
  Eigen::VectorXf b_, b_head_;
  // per-query workspaces.
  Eigen::MatrixXf x_, zx_;
  Eigen::VectorXf z_, h_, c_, y_;
  std::vector<TrackPoint> recent_;  // the last w_in + 1 samples, oldest first (capacity fixed)
  size_t count_ = 0;
  std::vector<double> input_;
};

}  // namespace evtraj
