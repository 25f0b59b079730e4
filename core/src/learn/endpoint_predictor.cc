#include "evtraj/core/learn/endpoint_predictor.h"

#include <algorithm>
#include <cmath>

#include "evtraj/core/learn/endpoint_windows.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/quantile.h"

namespace evtraj {

namespace {

void CheckTime(const std::vector<TrackPoint>& recent, size_t count, int64_t t_us, const char* who) {
  if (count == 0) return;
  EVTRAJ_CHECK(t_us >= recent[count - 1].t_us, who, ": sample at ", t_us,
               " us precedes the previous one at ", recent[count - 1].t_us, " us");
}

// Appends a sample to a buffer holding at most `capacity` samples (the oldest dropped), no
// allocation once `recent` has reserved capacity.
void PushRecent(std::vector<TrackPoint>& recent, size_t* count, size_t capacity, TrackPoint p) {
  if (*count == capacity) {
    std::copy(recent.begin() + 1, recent.begin() + *count, recent.begin());
    --*count;
  }
  recent[(*count)++] = p;
}

// The fraction s in [0, 1] along a -> b (a inside, b outside) where the segment leaves the box.
double ExitFraction(const EndPointRegion& r, double ax, double ay, double bx, double by) {
  double s = 1;
  const auto clip = [&s](double a, double b, double lo, double hi) {
    if (b < lo && b != a) s = std::min(s, (lo - a) / (b - a));
    if (b > hi && b != a) s = std::min(s, (hi - a) / (b - a));
  };
  clip(ax, bx, r.x_min_px, r.x_max_px);
  clip(ay, by, r.y_min_px, r.y_max_px);
  return std::clamp(s, 0.0, 1.0);
}

}  // namespace

void EndPointRegion::Validate() const {
  EVTRAJ_CHECK(std::isfinite(x_min_px) && std::isfinite(x_max_px) && x_min_px < x_max_px,
               "end-point region: x_min_px (", x_min_px, ") must be < x_max_px (", x_max_px, ")");
  EVTRAJ_CHECK(std::isfinite(y_min_px) && std::isfinite(y_max_px) && y_min_px < y_max_px,
               "end-point region: y_min_px (", y_min_px, ") must be < y_max_px (", y_max_px, ")");
}

EndPointRegion EstimateEndRegion(const std::vector<Track>& tracks, int width_px, int height_px) {
  EVTRAJ_CHECK(width_px > 0 && height_px > 0, "EstimateEndRegion: sensor ", width_px, "x",
               height_px, " px: expected positive sizes");
  std::vector<double> margins;
  for (const Track& t : tracks) {
    if (t.empty()) continue;
    const TrackPoint& e = t.back();
    const double d = std::min({e.u_px, (width_px - 1) - e.u_px, e.v_px, (height_px - 1) - e.v_px});
    margins.push_back(std::max(0.0, d));
  }
  EVTRAJ_CHECK(!margins.empty(), "EstimateEndRegion: no non-empty tracks");
  // at most a quarter of the smaller side, so the box stays a box.
  const double m = std::min(Median(margins), 0.25 * std::min(width_px, height_px));
  return {m, (width_px - 1) - m, m, (height_px - 1) - m};
}

PathEnd FindPathEnd(const EndPointRegion& region, double x0, double y0,
                    std::span<const double> xyt) {
  if (!region.Contains(x0, y0)) return {true, x0, y0, 0};
  double ax = x0, ay = y0, at = 0;
  for (size_t k = 0; k + 2 < xyt.size(); k += 3) {
    const double bx = xyt[k], by = xyt[k + 1], bt = xyt[k + 2];
    if (!region.Contains(bx, by)) {
      const double s = ExitFraction(region, ax, ay, bx, by);
      return {true, ax + s * (bx - ax), ay + s * (by - ay), at + s * (bt - at)};
    }
    ax = bx;
    ay = by;
    at = bt;
  }
  return {false, ax, ay, at};
}

std::vector<EndPointPrediction> PredictAlongTrack(EndPointPredictor& predictor,
                                                  const Track& track) {
  predictor.Reset();
  std::vector<EndPointPrediction> out;
  out.reserve(track.size());
  for (const TrackPoint& p : track) out.push_back(predictor.Push(p.t_us, p.u_px, p.v_px));
  return out;
}

std::vector<EndPointPrediction> PredictAtTrackerPoints(EndPointPredictor& predictor,
                                                       Sampler& sampler, const Track& raw) {
  predictor.Reset();
  sampler.Reset();
  std::vector<EndPointPrediction> out;
  out.reserve(raw.size());
  std::vector<TrackPoint> released;
  EndPointPrediction last;
  int64_t last_t_us = 0;
  for (const TrackPoint& p : raw) {
    released.clear();
    sampler.Push(p, &released);
    for (const TrackPoint& s : released) {
      last = predictor.Push(s.t_us, s.u_px, s.v_px);
      last_t_us = s.t_us;
    }
    EndPointPrediction now = last;
    if (now.valid) now.time_left_ms = std::max(0.0, now.time_left_ms - (p.t_us - last_t_us) * 1e-3);
    out.push_back(now);
  }
  return out;
}

// ---- ballistic ---------------------------------------------------------------------------------

void BallisticEndPointOptions::Validate() const {
  ballistic.Validate();
  EVTRAJ_CHECK(w_in >= ballistic.min_fit_samples,
               "ballistic end-point options: w_in must be >= ballistic.min_fit_samples (",
               ballistic.min_fit_samples, "), got ", w_in);
  EVTRAJ_CHECK(horizon_samples >= 1 && horizon_samples <= 1000000,
               "ballistic end-point options: horizon_samples must be in [1, 1e6], got ",
               horizon_samples);
  region.Validate();
}

BallisticEndPointPredictor::BallisticEndPointPredictor(const BallisticEndPointOptions& options)
    : options_(options) {
  options_.Validate();
  recent_.reserve(options_.w_in + 1);
  window_.w_out = options_.horizon_samples;
  window_.targets.assign(static_cast<size_t>(options_.horizon_samples) * 3, 0.0);
  window_.trajectory = {0};
  window_.t_now_us = {0};
}

EndPointPrediction BallisticEndPointPredictor::Push(int64_t t_us, double x_px, double y_px) {
  size_t count = recent_.size();
  CheckTime(recent_, count, t_us, "BallisticEndPointPredictor");
  if (count == static_cast<size_t>(options_.w_in) + 1) recent_.erase(recent_.begin());
  recent_.push_back({t_us, x_px, y_px});
  count = recent_.size();
  // inputs carry dT from their predecessor: the oldest held sample only supplies that.
  const int inputs = static_cast<int>(count) - 1;
  if (inputs < options_.ballistic.min_fit_samples) return {};
  window_.w_in = inputs;
  window_.inputs.resize(static_cast<size_t>(inputs) * 3);
  for (int k = 0; k < inputs; ++k) {
    const TrackPoint& p = recent_[k + 1];
    window_.inputs[3 * k] = p.u_px;
    window_.inputs[3 * k + 1] = p.v_px;
    window_.inputs[3 * k + 2] = static_cast<double>(p.t_us - recent_[k].t_us) * 1e-3;
  }
  const std::vector<double> path = PredictBallistic(window_, options_.ballistic);
  const PathEnd end = FindPathEnd(options_.region, x_px, y_px, path);
  if (!std::isfinite(end.x_px) || !std::isfinite(end.y_px) || !std::isfinite(end.toa_ms)) return {};
  return {true, end.x_px, end.y_px, std::max(0.0, end.toa_ms)};
}

// ---- seq2seq rollout ---------------------------------------------------------------------------

void RolloutEndPointOptions::Validate() const {
  region.Validate();
  EVTRAJ_CHECK(max_windows >= 1 && max_windows <= 10000,
               "rollout end-point options: max_windows must be in [1, 10000], got ", max_windows);
}

RolloutEndPointPredictor::RolloutEndPointPredictor(const Seq2SeqModel& model,
                                                   const RolloutEndPointOptions& options)
    : options_(options),
      online_(model),
      rollout_(model),
      w_in_(model.shape.w_in),
      w_out_(model.shape.w_out) {
  options_.Validate();
  const size_t capacity = static_cast<size_t>(w_in_) + 1 +
                          static_cast<size_t>(options_.max_windows) * static_cast<size_t>(w_out_);
  path_.reserve(capacity);
  xyt_.reserve(capacity * 3);
}

void RolloutEndPointPredictor::Reset() {
  online_.Reset();
  path_.clear();
  count_ = 0;
  last_windows_ = 0;
}

EndPointPrediction RolloutEndPointPredictor::Push(int64_t t_us, double x_px, double y_px) {
  // the real samples only: drop the previous query's rolled-out points.
  path_.resize(count_);
  const auto first = online_.Push(t_us, x_px, y_px);  // checks the time order
  if (count_ == static_cast<size_t>(w_in_) + 1) {
    path_.erase(path_.begin());
    --count_;
  }
  path_.push_back({t_us, x_px, y_px});
  ++count_;
  last_windows_ = 0;
  if (first.empty()) return {};

  xyt_.clear();
  std::span<const PredictedPoint> points = first;
  PathEnd end;
  while (true) {
    ++last_windows_;
    for (const PredictedPoint& q : points) {
      // a predicted time of arrival may step back a little: the path's clock never does.
      const int64_t t = std::max(q.t_us, path_.back().t_us);
      path_.push_back({t, q.x_px, q.y_px});
      xyt_.push_back(q.x_px);
      xyt_.push_back(q.y_px);
      xyt_.push_back(static_cast<double>(t - t_us) * 1e-3);
    }
    end = FindPathEnd(options_.region, x_px, y_px, xyt_);
    if (end.exited || last_windows_ >= options_.max_windows) break;
    // the next window's input: the path's last w_in + 1 points, predictions included.
    rollout_.Reset();
    std::span<const PredictedPoint> next;
    for (size_t k = path_.size() - (w_in_ + 1); k < path_.size(); ++k) {
      next = rollout_.Push(path_[k].t_us, path_[k].u_px, path_[k].v_px);
    }
    points = next;
  }
  return {true, end.x_px, end.y_px, std::max(0.0, end.toa_ms)};
}

// ---- direct model ------------------------------------------------------------------------------

DirectEndPointPredictor::DirectEndPointPredictor(const EndPointModel& model) : model_(model) {
  const EndPointShape& shape = model_.shape;
  shape.Validate();
  EVTRAJ_CHECK(model_.params.size() == shape.parameter_count(),
               "DirectEndPointPredictor: the model has ", model_.params.size(),
               " parameters, its shape needs ", shape.parameter_count());
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const auto layout = EndPointParamLayout(shape);
  const auto tensor = [&](size_t k) {
    const ParamTensor& t = layout[k];
    return Eigen::Map<const RowMat>(model_.params.data() + t.offset, t.rows, t.cols);
  };
  w_ih_ = tensor(0).cast<float>();
  w_hh_ = tensor(1).cast<float>();
  b_ = (tensor(2) + tensor(3)).cast<float>();
  w_head_ = tensor(4).cast<float>();
  b_head_ = tensor(5).cast<float>();
  const int n = shape.hidden_size;
  x_.resize(3, shape.w_in);
  zx_.resize(4 * n, shape.w_in);
  z_.resize(4 * n);
  h_.resize(n);
  c_.resize(n);
  y_.resize(3);
  recent_.resize(static_cast<size_t>(shape.w_in) + 1);
  input_.resize(static_cast<size_t>(shape.w_in) * 3);
}

EndPointPrediction DirectEndPointPredictor::Push(int64_t t_us, double x_px, double y_px) {
  CheckTime(recent_, count_, t_us, "DirectEndPointPredictor");
  PushRecent(recent_, &count_, recent_.size(), {t_us, x_px, y_px});
  const int w_in = model_.shape.w_in, n = model_.shape.hidden_size;
  EndPointInput(std::span<const TrackPoint>(recent_.data(), count_), w_in, input_.data());
  const Normalization& norm = model_.normalization;
  for (int k = 0; k < w_in; ++k)
    for (int c = 0; c < 3; ++c)
      x_(c, k) = static_cast<float>((input_[3 * k + c] - norm.input_mean[c]) / norm.input_std[c]);
  // the encoder from a zero state (gate order i, f, g, o), input projections all at once.
  zx_.noalias() = w_ih_ * x_;
  zx_.colwise() += b_;
  h_.setZero();
  c_.setZero();
  for (int t = 0; t < w_in; ++t) {
    z_ = zx_.col(t);
    z_.noalias() += w_hh_ * h_;
    z_.head(2 * n) = z_.head(2 * n).array().logistic();
    z_.segment(2 * n, n) = z_.segment(2 * n, n).array().tanh();
    z_.tail(n) = z_.tail(n).array().logistic();
    c_ = z_.segment(n, n).cwiseProduct(c_) + z_.head(n).cwiseProduct(z_.segment(2 * n, n));
    h_ = z_.tail(n).cwiseProduct(c_.array().tanh().matrix());
  }
  y_.noalias() = w_head_ * h_;
  y_ += b_head_;
  double y[3];
  for (int c = 0; c < 3; ++c) y[c] = y_(c) * norm.target_std[c] + norm.target_mean[c];
  return {true, y[0], y[1], std::max(0.0, y[2])};
}

}  // namespace evtraj
