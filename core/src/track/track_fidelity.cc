#include "evtraj/core/track/track_fidelity.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "evtraj/core/track/rates.h"
#include "evtraj/core/track/track_stats.h"
#include "evtraj/core/util/error.h"

namespace evtraj {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Least-squares polynomial of `degree` in s (seconds from point lo) fitted to u (of_u) or v over
// points [lo, hi); returns its s^degree coefficient, or NaN when ill-posed.
double LeadingCoefficient(const Track& t, size_t lo, size_t hi, int degree, bool of_u) {
  const size_t n = hi - lo;
  if (n < static_cast<size_t>(degree) + 1) return kNaN;
  Eigen::MatrixXd a(n, degree + 1);
  Eigen::VectorXd y(n);
  for (size_t i = 0; i < n; ++i) {
    const double s = (t[lo + i].t_us - t[lo].t_us) * 1e-6;
    for (int k = 0; k <= degree; ++k) a(i, k) = std::pow(s, k);
    y(i) = of_u ? t[lo + i].u_px : t[lo + i].v_px;
  }
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(y);
  return std::isfinite(x(degree)) ? x(degree) : kNaN;
}

// The parabola v = a + b s + c s^2: c.
double ParabolaCurvature(const Track& t, size_t lo, size_t hi) {
  return LeadingCoefficient(t, lo, hi, 2, false);
}

// Along-motion RMS residual of quadratics u(t), v(t) over points [lo, hi) (the direction from
// the fitted velocity at each point), px; NaN when ill-posed.
double AlongMotionResidual(const Track& t, size_t lo, size_t hi) {
  const size_t n = hi - lo;
  const double t0 = 0.5 * (t[lo].t_us + t[hi - 1].t_us);
  Eigen::MatrixXd a(n, 3);
  Eigen::MatrixXd y(n, 2);
  for (size_t i = 0; i < n; ++i) {
    const double s = (t[lo + i].t_us - t0) * 1e-6;
    a.row(i) << 1, s, s * s;
    y.row(i) << t[lo + i].u_px, t[lo + i].v_px;
  }
  const Eigen::MatrixXd c = a.colPivHouseholderQr().solve(y);  // 3 x 2
  const Eigen::MatrixXd r = y - a * c;
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    const double s = a(i, 1);
    const Eigen::Vector2d v(c(1, 0) + 2 * c(2, 0) * s, c(1, 1) + 2 * c(2, 1) * s);
    if (!(v.norm() > 0)) return kNaN;
    const double along = r.row(i).dot(v.normalized());
    sum += along * along;
  }
  const double rms = std::sqrt(sum / static_cast<double>(n));
  return std::isfinite(rms) ? rms : kNaN;
}

// The falling / rising half ratios of the complete arc between bounce instants b0 < b1 (µs),
// appended to `f` when both halves are long enough.
void MeasureArcHalves(const Track& t, int64_t b0, int64_t b1, const TrajectoryFidelityOptions& o,
                      TrajectoryFidelity* f) {
  auto first_at = [&](int64_t us) {
    return static_cast<size_t>(
        std::lower_bound(t.begin(), t.end(), us,
                         [](const TrackPoint& p, int64_t x) { return p.t_us < x; }) -
        t.begin());
  };
  const size_t lo = first_at(b0 + o.half_arc_skip_us);
  const size_t hi = first_at(b1 - o.half_arc_skip_us + 1);
  if (hi <= lo + 2) return;
  size_t top = lo;  // the apex: the highest point in the image
  for (size_t i = lo; i < hi; ++i)
    if (t[i].v_px < t[top].v_px) top = i;
  auto long_enough = [&](size_t a, size_t b) {
    return static_cast<int>(b - a) >= o.min_arc_points &&
           t[b - 1].t_us - t[a].t_us >= o.min_half_arc_us;
  };
  // the apex point belongs to both halves
  if (!long_enough(lo, top + 1) || !long_enough(top, hi)) return;
  const double rise = ParabolaCurvature(t, lo, top + 1), fall = ParabolaCurvature(t, top, hi);
  if (std::isfinite(rise) && std::isfinite(fall) && rise > 0)
    f->fall_rise_gravity.push_back(fall / rise);
  const double u_rise = LeadingCoefficient(t, lo, top + 1, 1, true),
               u_fall = LeadingCoefficient(t, top, hi, 1, true);
  if (std::isfinite(u_rise) && std::isfinite(u_fall) && u_rise != 0)
    f->fall_rise_u_speed.push_back(std::abs(u_fall / u_rise));
}

}  // namespace

TrajectoryFidelity MeasureFidelity(const Track& track, const TrajectoryFidelityOptions& o) {
  EVTRAJ_CHECK(!track.empty(), "MeasureFidelity: empty track");
  TrajectoryFidelity f;
  f.duration_s = (track.back().t_us - track.front().t_us) * 1e-6;
  // FindBouncesUs gives instants on the track's own clock (not relative to its first point: a
  // track that starts late, as tracker output does, would otherwise cut its arcs late)
  const std::vector<int64_t> bounce_us = FindBouncesUs(track, o.shape);
  f.bounces = static_cast<int>(bounce_us.size());
  // bounce instants on the track's clock, and the index of the first point at or after each
  std::vector<size_t> cut;
  double line = 0;
  for (int64_t t : bounce_us) {
    const auto it = std::lower_bound(track.begin(), track.end(), t,
                                     [](const TrackPoint& p, int64_t x) { return p.t_us < x; });
    const size_t i = std::min<size_t>(it - track.begin(), track.size() - 1);
    cut.push_back(i);
    // the lowest point (largest image y) within the bounce's neighbourhood
    double v = track[i].v_px;
    for (size_t j = i; j-- > 0 && track[i].t_us - track[j].t_us <= o.shape.peak_halfwidth_us;)
      v = std::max(v, track[j].v_px);
    for (size_t j = i;
         j < track.size() && track[j].t_us - track[i].t_us <= o.shape.peak_halfwidth_us; ++j)
      v = std::max(v, track[j].v_px);
    line += v;
  }
  f.bounce_line_px = cut.empty() ? kNaN : line / cut.size();
  // arcs: [0, c0), [c0, c1), ..., [c_last, n); points within 15 ms of a bounce are left out (the
  // contact itself is not ballistic)
  std::vector<size_t> edges = {0};
  edges.insert(edges.end(), cut.begin(), cut.end());
  edges.push_back(track.size());
  double previous_apex = kNaN;
  for (size_t k = 0; k + 1 < edges.size(); ++k) {
    size_t lo = edges[k], hi = edges[k + 1];
    constexpr int64_t kContactUs = 15'000;
    if (k > 0)
      while (lo < hi && track[lo].t_us - track[edges[k]].t_us < kContactUs) ++lo;
    if (k + 1 < edges.size() - 1)
      while (hi > lo && track[edges[k + 1] - 1].t_us - track[hi - 1].t_us < kContactUs &&
             track[edges[k + 1]].t_us - track[hi - 1].t_us < kContactUs)
        --hi;
    if (hi <= lo) continue;
    const bool long_enough = static_cast<int>(hi - lo) >= o.min_arc_points &&
                             track[hi - 1].t_us - track[lo].t_us >= o.min_arc_us;
    if (long_enough) {
      const double c = ParabolaCurvature(track, lo, hi);
      if (std::isfinite(c)) f.gravity_pxps2.push_back(2 * c);
    }
    // the arc's apex, when it lies inside the arc (the ball rose and fell within it): its
    // height above the bounce line, over that of the arc before it
    double apex = kNaN;
    if (std::isfinite(f.bounce_line_px)) {
      size_t top = lo;
      for (size_t i = lo; i < hi; ++i)
        if (track[i].v_px < track[top].v_px) top = i;
      constexpr int64_t kInsideUs = 20'000;
      if (track[top].t_us - track[lo].t_us >= kInsideUs &&
          track[hi - 1].t_us - track[top].t_us >= kInsideUs)
        apex = f.bounce_line_px - track[top].v_px;
    }
    if (std::isfinite(apex) && std::isfinite(previous_apex) && previous_apex > 0)
      f.apex_ratio.push_back(apex / previous_apex);
    previous_apex = apex;
  }
  for (size_t k = 0; k + 1 < bounce_us.size(); ++k)
    MeasureArcHalves(track, bounce_us[k], bounce_us[k + 1], o, &f);
  std::vector<double> timing;
  const auto w = static_cast<size_t>(o.timing_window);
  for (size_t lo = 0; w >= 4 && lo + w <= track.size(); lo += w / 2) {
    const int64_t a = track[lo].t_us, b = track[lo + w - 1].t_us;
    if (b - a > o.timing_max_span_us) continue;
    if (std::any_of(bounce_us.begin(), bounce_us.end(),
                    [&](int64_t x) { return x >= a && x <= b; }))
      continue;
    const double r = AlongMotionResidual(track, lo, lo + w);
    if (std::isfinite(r)) timing.push_back(r);
  }
  if (timing.empty()) {
    f.timing_jitter_px = kNaN;
  } else {
    std::nth_element(timing.begin(), timing.begin() + timing.size() / 2, timing.end());
    f.timing_jitter_px = timing[timing.size() / 2];
  }
  const JitterStats j = ComputeJitterStats({track}, o.jitter_window, o.jitter_order);
  f.jitter_px = j.points > 0 ? j.rms_px : kNaN;
  const SpacingStats s = ComputeSpacingStats({track});
  f.spacing_px = s.steps > 0 ? s.mean_px : kNaN;
  f.spacing_cv = s.steps > 0 ? s.cv : kNaN;
  f.rate_hz = track.size() >= 2 && f.duration_s > 0 ? (track.size() - 1) / f.duration_s : kNaN;
  return f;
}

}  // namespace evtraj
