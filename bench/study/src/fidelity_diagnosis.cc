// The fidelity table's diagnoses (fidelity_diagnosis.h): per-track, per-arc and per-bounce
// measurements of both sets, compared with bootstrap intervals and KS tests, and the sentence
// each comparison supports.
#include "evtraj/study/fidelity_diagnosis.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "evtraj/core/track/track_fidelity.h"
#include "evtraj/core/track/track_shape.h"
#include "evtraj/core/track/track_stats.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/ks_test.h"
#include "evtraj/core/util/quantile.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/study/excess_by_throw.h"

namespace evtraj::study {

namespace {

using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// As track_fidelity.cc: points this close to a bounce are not part of an arc, and an arc is
// fitted when it spans this long with this many points.
constexpr int64_t kContactUs = 15'000;
constexpr int64_t kMinArcUs = 80'000;
constexpr int kMinArcPoints = 8;
// The sides of a bounce fitted for its corner: from 12 to 70 ms away from the lowest point.
constexpr int64_t kSideNearUs = 12'000;
constexpr int64_t kSideFarUs = 70'000;
// The span either side of a bounce's corner over which the track's offset from the V is taken.
constexpr double kNearCornerS = 0.012;
// A gap between two points longer than this is a dropout of the tracker.
constexpr int64_t kGapUs = 10'000;
// The first points of a track, where the recorded hand holds the ball before the throw; and a
// pause there longer than this is a hold.
constexpr double kEntryShare = 0.15;
constexpr double kHoldMs = 30;

std::vector<double> Finite(const std::vector<double>& x) {
  std::vector<double> out;
  for (double v : x)
    if (std::isfinite(v)) out.push_back(v);
  return out;
}

double Median(std::vector<double> x) {
  x = Finite(x);
  if (x.empty()) return kNaN;
  std::sort(x.begin(), x.end());
  return QuantileSorted(x, 0.5);
}

// Least-squares polynomial of degree 2 (3 coefficients, t in s from t0) through (t, y).
Eigen::Vector3d FitParabola(const std::vector<double>& t, const std::vector<double>& y) {
  Eigen::MatrixXd a(t.size(), 3);
  Eigen::VectorXd b(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    a(i, 0) = 1;
    a(i, 1) = t[i];
    a(i, 2) = t[i] * t[i];
    b(i) = y[i];
  }
  return a.colPivHouseholderQr().solve(b);
}

// The arcs of a track as MeasureFidelity cuts them (bounce instants of FindBouncesUs, 15 ms left
// out on either side of a contact), each with parabolas fitted to v(t) and u(t).
std::vector<ArcMeasure> MeasureArcs(const Track& track, const std::vector<int64_t>& bounce_us) {
  std::vector<size_t> edges = {0};
  for (int64_t t : bounce_us) {
    const auto it = std::lower_bound(track.begin(), track.end(), t,
                                     [](const TrackPoint& p, int64_t x) { return p.t_us < x; });
    edges.push_back(std::min<size_t>(it - track.begin(), track.size() - 1));
  }
  edges.push_back(track.size());
  std::vector<ArcMeasure> out;
  const size_t arcs = edges.size() - 1;
  for (size_t k = 0; k < arcs; ++k) {
    size_t lo = edges[k], hi = edges[k + 1];
    if (k > 0)
      while (lo < hi && track[lo].t_us - track[edges[k]].t_us < kContactUs) ++lo;
    if (k + 1 < arcs)
      while (hi > lo && track[edges[k + 1] - 1].t_us - track[hi - 1].t_us < kContactUs &&
             track[edges[k + 1]].t_us - track[hi - 1].t_us < kContactUs)
        --hi;
    if (hi <= lo || static_cast<int>(hi - lo) < kMinArcPoints ||
        track[hi - 1].t_us - track[lo].t_us < kMinArcUs)
      continue;
    std::vector<double> t, u, v;
    for (size_t i = lo; i < hi; ++i) {
      t.push_back((track[i].t_us - track[lo].t_us) * 1e-6);
      u.push_back(track[i].u_px);
      v.push_back(track[i].v_px);
    }
    ArcMeasure a;
    a.kind = arcs == 1 ? "whole" : k == 0 ? "entry" : k + 1 == arcs ? "exit" : "between";
    a.gravity_pxps2 = 2 * FitParabola(t, v)(2);
    a.u_accel_pxps2 = 2 * FitParabola(t, u)(2);
    if (std::isfinite(a.gravity_pxps2) && std::isfinite(a.u_accel_pxps2)) out.push_back(a);
  }
  return out;
}

// A bounce's line, the corner of its V and the rounding between them.
BounceMeasure MeasureBounce(const Track& track, int64_t t_bounce_us) {
  BounceMeasure b;
  b.apex_px = b.rounding_px = b.window_ms = b.before_px = b.after_px = kNaN;
  // the lowest point within ±20 ms of the first point at or after the instant (as
  // MeasureFidelity's bounce line)
  const auto it = std::lower_bound(track.begin(), track.end(), t_bounce_us,
                                   [](const TrackPoint& p, int64_t x) { return p.t_us < x; });
  const size_t i0 = std::min<size_t>(it - track.begin(), track.size() - 1);
  const TrackShapeOptions shape;
  size_t low = i0;
  for (size_t j = 0; j < track.size(); ++j)
    if (std::llabs(track[j].t_us - track[i0].t_us) <= shape.peak_halfwidth_us &&
        track[j].v_px > track[low].v_px)
      low = j;
  b.u_px = track[low].u_px;
  b.line_px = track[low].v_px;
  // parabolas on both sides of the lowest point, t in s from it
  const int64_t tl = track[low].t_us;
  std::vector<double> tb, vb, ta, va;
  for (const TrackPoint& p : track) {
    const int64_t d = p.t_us - tl;
    if (d <= -kSideNearUs && d >= -kSideFarUs) tb.push_back(d * 1e-6), vb.push_back(p.v_px);
    if (d >= kSideNearUs && d <= kSideFarUs) ta.push_back(d * 1e-6), va.push_back(p.v_px);
  }
  if (tb.size() < 6 || ta.size() < 6) return b;
  const Eigen::Vector3d pb = FitParabola(tb, vb), pa = FitParabola(ta, va);
  // where they meet nearest the lowest point (within ±15 ms)
  const Eigen::Vector3d d = pb - pa;
  double t_meet = kNaN;
  if (std::abs(d(2)) < 1e-9) {
    if (std::abs(d(1)) > 1e-9) t_meet = -d(0) / d(1);
  } else {
    const double disc = d(1) * d(1) - 4 * d(2) * d(0);
    if (disc >= 0) {
      const double r1 = (-d(1) + std::sqrt(disc)) / (2 * d(2));
      const double r2 = (-d(1) - std::sqrt(disc)) / (2 * d(2));
      t_meet = std::abs(r1) < std::abs(r2) ? r1 : r2;
    }
  }
  if (!std::isfinite(t_meet) || std::abs(t_meet) > 0.015) return b;
  const double slope_down = pb(1) + 2 * pb(2) * t_meet;  // v grows towards the table
  const double slope_up = -(pa(1) + 2 * pa(2) * t_meet);
  b.apex_px = pb(0) + pb(1) * t_meet + pb(2) * t_meet * t_meet;
  b.rounding_px = b.apex_px - b.line_px;
  // a boxcar of width W over a V of slopes a (in) and b (out) lowers its peak by W ab / 2(a + b)
  if (slope_down > 0 && slope_up > 0 && b.rounding_px > 0)
    b.window_ms = 1e3 * 2 * (slope_down + slope_up) * b.rounding_px / (slope_down * slope_up);
  // the track's mean offset from the V on either side of the corner
  double sum[2] = {0, 0};
  int n[2] = {0, 0};
  for (const TrackPoint& p : track) {
    const double x = (p.t_us - tl) * 1e-6, from_corner = x - t_meet;
    if (std::abs(from_corner) >= kNearCornerS) continue;
    const bool after = from_corner >= 0;
    const Eigen::Vector3d& side = after ? pa : pb;
    sum[after] += p.v_px - (side(0) + side(1) * x + side(2) * x * x);
    ++n[after];
  }
  if (n[0] >= 2) b.before_px = sum[0] / n[0];
  if (n[1] >= 2) b.after_px = sum[1] / n[1];
  return b;
}

std::string F(double x, int digits = 2) {
  if (!std::isfinite(x)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

std::string P(double p) {
  char buf[32];
  if (p < 1e-3)
    std::snprintf(buf, sizeof buf, "%.0e", p);
  else
    std::snprintf(buf, sizeof buf, "%.3f", p);
  return buf;
}

json QuantityJson(const DiagnosisQuantity& q, const std::string& unit) {
  return {{"unit", unit},
          {"synthetic_median", q.synthetic},
          {"recorded_median", q.recorded},
          {"difference", q.difference},
          {"ci_low", q.ci_low},
          {"ci_high", q.ci_high},
          {"ks_p", q.ks_p},
          {"n_synthetic", q.n_synthetic},
          {"n_recorded", q.n_recorded}};
}

// "name a vs b unit (p X)": a synthetic-vs-recorded clause.
std::string Clause(const std::string& name, const DiagnosisQuantity& q, const std::string& unit,
                   int digits = 2) {
  return (name.empty() ? "" : name + " ") + F(q.synthetic, digits) + " vs " +
         F(q.recorded, digits) + (unit.empty() ? "" : " " + unit) + " (KS p " + P(q.ks_p) + ")";
}

bool Differs(const DiagnosisQuantity& q, double alpha) {
  return q.n_synthetic > 0 && q.n_recorded > 0 && q.ks_p < alpha;
}

// Least-squares slope of y on x with a bootstrap interval over the pairs.
struct Slope {
  double value = kNaN, ci_low = kNaN, ci_high = kNaN;
};
Slope BootstrapSlope(const std::vector<double>& x, const std::vector<double>& y,
                     const FidelityDiagnosisOptions& o, uint64_t seed) {
  auto slope = [&](const std::vector<size_t>& idx) {
    double mx = 0, my = 0;
    for (size_t i : idx) mx += x[i], my += y[i];
    mx /= idx.size(), my /= idx.size();
    double sxy = 0, sxx = 0;
    for (size_t i : idx) sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
    return sxx > 0 ? sxy / sxx : kNaN;
  };
  Slope s;
  const size_t n = x.size();
  if (n < 3) return s;
  std::vector<size_t> all(n);
  for (size_t i = 0; i < n; ++i) all[i] = i;
  s.value = slope(all);
  Rng rng(seed);
  std::vector<double> boot;
  std::vector<size_t> idx(n);
  for (int r = 0; r < o.resamples; ++r) {
    for (size_t& i : idx) i = rng.Below(n);
    const double b = slope(idx);
    if (std::isfinite(b)) boot.push_back(b);
  }
  if (boot.empty()) return s;
  std::sort(boot.begin(), boot.end());
  s.ci_low = QuantileSorted(boot, (1 - o.level) / 2);
  s.ci_high = QuantileSorted(boot, 1 - (1 - o.level) / 2);
  return s;
}

struct Sets {
  std::vector<TrackMeasure> synthetic, recorded;
};

// One sample per track (or per arc / bounce) of both sets.
using Getter = std::function<void(const TrackMeasure&, std::vector<double>*)>;
DiagnosisQuantity Compare(const Sets& s, const Getter& get, const FidelityDiagnosisOptions& o,
                          uint64_t seed) {
  std::vector<double> a, b;
  for (const TrackMeasure& m : s.synthetic) get(m, &a);
  for (const TrackMeasure& m : s.recorded) get(m, &b);
  return CompareSamples(a, b, o, seed);
}

Getter PerTrack(double TrackMeasure::*field) {
  return [field](const TrackMeasure& m, std::vector<double>* out) { out->push_back(m.*field); };
}

// ---- the diagnoses, one per statistic ----

// Duration = entry + inside + exit (the parts of the track near the border and away from it).
json DiagnoseDuration(const Sets& s, const FidelityDiagnosisOptions& o) {
  const DiagnosisQuantity entry = Compare(s, PerTrack(&TrackMeasure::entry_s), o, o.seed + 1);
  const DiagnosisQuantity inside = Compare(s, PerTrack(&TrackMeasure::inside_s), o, o.seed + 2);
  const DiagnosisQuantity exit = Compare(s, PerTrack(&TrackMeasure::exit_s), o, o.seed + 3);
  const DiagnosisQuantity speed =
      Compare(s, PerTrack(&TrackMeasure::inside_u_speed_pxps), o, o.seed + 4);
  // the recorded throws' slow tail: how many are slower than 90 % of the synthetic ones
  std::vector<double> sa;
  for (const TrackMeasure& m : s.synthetic)
    if (std::isfinite(m.inside_u_speed_pxps)) sa.push_back(m.inside_u_speed_pxps);
  std::sort(sa.begin(), sa.end());
  double slow = 0, counted = 0;
  const double p10 = sa.empty() ? kNaN : QuantileSorted(sa, 0.1);
  for (const TrackMeasure& m : s.recorded)
    if (std::isfinite(m.inside_u_speed_pxps)) slow += m.inside_u_speed_pxps < p10, ++counted;
  const double slow_share = counted > 0 ? slow / counted : kNaN;
  // drift of the recording session: recorded speed against file order
  std::vector<double> order, rspeed;
  for (size_t i = 0; i < s.recorded.size(); ++i)
    if (std::isfinite(s.recorded[i].inside_u_speed_pxps))
      order.push_back(static_cast<double>(i)), rspeed.push_back(s.recorded[i].inside_u_speed_pxps);
  const Slope drift = BootstrapSlope(order, rspeed, o, o.seed + 5);
  // the part with the largest difference of medians is the one to look at
  struct Part {
    const char* name;
    const DiagnosisQuantity* q;
    std::string effect;
  } parts[] = {
      {"entry", &entry, "the tracker's acquisition as the ball enters the view"},
      {"inside", &inside,
       "the throws' image speed (" + Clause("u speed inside", speed, "px/s", 0) + "; " +
           F(100 * slow_share, 0) +
           " % of the recorded throws are slower than 90 % of the synthetic ones): the throw "
           "speed/depth distribution"},
      {"exit", &exit,
       "where tracks stop at the exit border (the tracker losing the ball or the recording "
       "ending)"}};
  const Part* main = &parts[0];
  for (const Part& p : parts)
    if (std::abs(p.q->difference) > std::abs(main->q->difference)) main = &p;
  std::string text = "duration = entry + inside + exit (" + F(o.border_margin_px, 0) +
                     " px from the border): " + Clause("entry", entry, "s", 3) + ", " +
                     Clause("inside", inside, "s", 3) + ", " + Clause("exit", exit, "s", 3) +
                     "; the largest part is the " + main->name + ": " + main->effect;
  for (const Part& p : parts)
    if (&p != main && Differs(*p.q, o.alpha))
      text += "; also the " + std::string(p.name) + " (" + F(1e3 * p.q->difference, 0) +
              " ms): " + p.effect;
  const bool drifts = std::isfinite(drift.ci_low) && (drift.ci_low > 0 || drift.ci_high < 0);
  if (drifts)
    text += "; the recorded session drifts: speed " + F(10 * drift.value, 1) +
            " px/s per 10 throws [" + F(10 * drift.ci_low, 1) + ", " + F(10 * drift.ci_high, 1) +
            "] over file order (a scene calibrated on some of the throws misses the others)";
  return {{"text", text},
          {"evidence",
           {{"entry", QuantityJson(entry, "s")},
            {"inside", QuantityJson(inside, "s")},
            {"exit", QuantityJson(exit, "s")},
            {"inside_u_speed", QuantityJson(speed, "px/s")},
            {"recorded_slower_than_synthetic_p10", slow_share},
            {"recorded_speed_drift_per_throw",
             {{"unit", "px/s per throw"},
              {"slope", drift.value},
              {"ci_low", drift.ci_low},
              {"ci_high", drift.ci_high}}}}}};
}

// Rate = raw path speed / spacing, and the raw path = the ball's path x the jitter's inflation.
json DiagnoseRate(const Sets& s, const json& table, const FidelityDiagnosisOptions& o) {
  const DiagnosisQuantity speed =
      Compare(s, PerTrack(&TrackMeasure::path_speed_pxps), o, o.seed + 11);
  const DiagnosisQuantity inflation =
      Compare(s, PerTrack(&TrackMeasure::path_inflation), o, o.seed + 12);
  const DiagnosisQuantity gaps = Compare(s, PerTrack(&TrackMeasure::gap_share), o, o.seed + 13);
  double spacing_p = kNaN;
  for (const json& row : table["rows"])
    if (row["statistic"] == "raw spacing") spacing_p = row["ks_p"].get<double>();
  // the relative differences of the three factors: the largest names the cause
  auto rel = [](const DiagnosisQuantity& q) { return std::abs(q.difference / q.recorded); };
  const bool jitter_larger = rel(inflation) > rel(speed);
  std::string text = "rate = ball path speed x path inflation by jitter / spacing: " +
                     Clause("path speed (10 ms grid)", speed, "px/s", 0) + ", " +
                     Clause("inflation", inflation, "", 3) + ", spacing KS p " + P(spacing_p) +
                     "; ";
  const DiagnosisQuantity& main = jitter_larger ? inflation : speed;
  text += "the larger part (" + F(100 * main.difference / main.recorded, 1) + " %, KS p " +
          P(main.ks_p) + ") is " +
          (jitter_larger ? "the jitter's inflation of the path: a noisier tracker output crosses "
                           "the spatial delta more often (see the jitter row)"
                         : "the ball's image speed: the throws' speed, the same cause as the "
                           "duration, not the tracker's granularity");
  if (Differs(gaps, o.alpha))
    text += "; tracker dropouts differ (" + Clause("time in gaps > 10 ms", gaps, "", 3) + ")";
  return {{"text", text},
          {"evidence",
           {{"path_speed", QuantityJson(speed, "px/s")},
            {"path_inflation", QuantityJson(inflation, "")},
            {"gap_share", QuantityJson(gaps, "")}}}};
}

json DiagnoseBounceLine(const Sets& s, const FidelityDiagnosisOptions& o) {
  auto per_bounce = [](double BounceMeasure::*field) -> Getter {
    return [field](const TrackMeasure& m, std::vector<double>* out) {
      for (const BounceMeasure& b : m.bounces) out->push_back(b.*field);
    };
  };
  const DiagnosisQuantity apex = Compare(s, per_bounce(&BounceMeasure::apex_px), o, o.seed + 21);
  const DiagnosisQuantity rounding =
      Compare(s, per_bounce(&BounceMeasure::rounding_px), o, o.seed + 22);
  const DiagnosisQuantity window =
      Compare(s, per_bounce(&BounceMeasure::window_ms), o, o.seed + 23);
  const DiagnosisQuantity before =
      Compare(s, per_bounce(&BounceMeasure::before_px), o, o.seed + 26);
  const DiagnosisQuantity after = Compare(s, per_bounce(&BounceMeasure::after_px), o, o.seed + 27);
  // the line's tilt across the image (camera roll against the table)
  auto tilt = [&](const std::vector<TrackMeasure>& set, uint64_t seed) {
    std::vector<double> x, y;
    for (const TrackMeasure& m : set)
      for (const BounceMeasure& b : m.bounces) x.push_back(b.u_px), y.push_back(b.line_px);
    return BootstrapSlope(x, y, o, seed);
  };
  const Slope ts = tilt(s.synthetic, o.seed + 24), tr = tilt(s.recorded, o.seed + 25);
  const bool tilt_differs = std::isfinite(ts.ci_low) && std::isfinite(tr.ci_low) &&
                            (ts.ci_low > tr.ci_high || tr.ci_low > ts.ci_high);
  // line = corner - rounding: the larger of the two differences carries the line's
  const bool rounding_larger = std::abs(rounding.difference) >= std::abs(apex.difference);
  std::string text = "bounce line = corner of the V - the tracker's rounding of it: " +
                     Clause("corner", apex, "px", 1) + ", " + F(apex.difference, 2) + " [" +
                     F(apex.ci_low, 2) + ", " + F(apex.ci_high, 2) + "]; " +
                     Clause("rounding", rounding, "px", 2) + ", " + F(rounding.difference, 2) +
                     " [" + F(rounding.ci_low, 2) + ", " + F(rounding.ci_high, 2) + "]; ";
  if (rounding_larger)
    text += "the rounding is the larger part (boxcar " + F(window.synthetic, 1) + " vs " +
            F(window.recorded, 1) +
            " ms where it is positive): the tracker's time window at the bounce (queue events "
            "over the event rate per px of motion), not the camera or the table";
  else
    text +=
        "the corner is the larger part: where the table is in the image (camera "
        "pitch/height, contact point, spread of bounce depths)";
  if (Differs(after, o.alpha) || Differs(before, o.alpha))
    text += "; about the corner the track is off the V by " + Clause("before", before, "px", 2) +
            ", " + Clause("after", after, "px", 2) +
            " (+ = below; a queue mean rounds the corner, both < 0; a mean biased towards the "
            "leading edge stays below the rising arc while its queue refills, after > 0)";
  if (tilt_differs)
    text += "; the line's tilt across the image differs (" + F(ts.value, 4) + " vs " +
            F(tr.value, 4) + " px/px): camera roll";
  return {
      {"text", text},
      {"evidence",
       {{"apex_line", QuantityJson(apex, "px")},
        {"rounding", QuantityJson(rounding, "px")},
        {"rounding_window", QuantityJson(window, "ms")},
        {"off_v_before", QuantityJson(before, "px")},
        {"off_v_after", QuantityJson(after, "px")},
        {"tilt_synthetic",
         {{"unit", "px/px"}, {"slope", ts.value}, {"ci_low", ts.ci_low}, {"ci_high", ts.ci_high}}},
        {"tilt_recorded",
         {{"unit", "px/px"},
          {"slope", tr.value},
          {"ci_low", tr.ci_low},
          {"ci_high", tr.ci_high}}}}}};
}

json DiagnoseGravity(const Sets& s, const FidelityDiagnosisOptions& o) {
  auto per_arc = [](const std::string& kind, double ArcMeasure::*field) -> Getter {
    return [kind, field](const TrackMeasure& m, std::vector<double>* out) {
      for (const ArcMeasure& a : m.arcs)
        if (kind == a.kind) out->push_back(a.*field);
    };
  };
  json evidence = json::object();
  std::vector<std::string> hooks;
  struct Kind {
    const char* name;
    DiagnosisQuantity g, u;
  };
  std::vector<Kind> kinds;
  uint64_t seed = o.seed + 31;
  for (const char* kind : {"entry", "between", "exit", "whole"}) {
    Kind k{kind, Compare(s, per_arc(kind, &ArcMeasure::gravity_pxps2), o, seed),
           Compare(s, per_arc(kind, &ArcMeasure::u_accel_pxps2), o, seed + 1)};
    seed += 2;
    evidence[std::string(kind) + "_gravity"] = QuantityJson(k.g, "px/s^2");
    evidence[std::string(kind) + "_u_accel"] = QuantityJson(k.u, "px/s^2");
    kinds.push_back(k);
  }
  const DiagnosisQuantity between_g = kinds[1].g, between_u = kinds[1].u;
  const bool between_seen = between_u.n_synthetic > 0 && between_u.n_recorded > 0;
  // a hook: the arcs at the border bend (gravity and u'' differ) while complete arcs' u'' does not
  for (const Kind& k : {kinds[0], kinds[2]})
    if (Differs(k.g, o.alpha) && Differs(k.u, o.alpha) &&
        !(between_seen && Differs(between_u, o.alpha)))
      hooks.push_back(std::string(k.name) + " arcs: " + Clause("gravity", k.g, "px/s^2", 0) +
                      " with " + Clause("u''", k.u, "px/s^2", 0));
  std::string text;
  if (!hooks.empty()) {
    text = "the tracker at the image border: ";
    for (size_t i = 0; i < hooks.size(); ++i) text += (i ? "; " : "") + hooks[i];
    text += " (a hook bends the arcs where the ball enters or leaves the view)";
  }
  const std::string between =
      "complete arcs between bounces: " + Clause("gravity", between_g, "px/s^2", 0) + ", " +
      F(100 * between_g.difference / between_g.recorded, 1) + " % [" +
      F(100 * between_g.ci_low / between_g.recorded, 1) + ", " +
      F(100 * between_g.ci_high / between_g.recorded, 1) + "]";
  if (Differs(between_g, o.alpha))
    text += (text.empty() ? "" : "; ") + between +
            ": image-plane gravity of free flight (depth of the throws / focal length)";
  else if (between_g.n_synthetic > 0 && between_g.n_recorded > 0)
    text += (text.empty() ? "" : "; ") + between + " (agree)";
  if (between_seen)
    text += "; horizontal deceleration of complete arcs " + F(between_u.synthetic, 0) + " vs " +
            F(between_u.recorded, 0) + " px/s^2, " + F(-between_u.difference, 0) + " [" +
            F(-between_u.ci_high, 0) + ", " + F(-between_u.ci_low, 0) + "] more in the recorded (" +
            (Differs(between_u, o.alpha) ? "differs: drag or spin" : "no sign of drag") + ")";
  if (text.empty()) text = "no arc kind differs alone: the mixture of arc kinds";
  return {{"text", text}, {"evidence", evidence}};
}

json DiagnoseJitter(const Sets& s, const FidelityDiagnosisOptions& o) {
  const DiagnosisQuantity along =
      Compare(s, PerTrack(&TrackMeasure::jitter_along_px), o, o.seed + 41);
  const DiagnosisQuantity across =
      Compare(s, PerTrack(&TrackMeasure::jitter_across_px), o, o.seed + 42);
  // the component whose mean square differs more carries the difference
  const double d_along = along.synthetic * along.synthetic - along.recorded * along.recorded;
  const double d_across = across.synthetic * across.synthetic - across.recorded * across.recorded;
  const bool mostly_across = std::abs(d_across) >= std::abs(d_along);
  const DiagnosisQuantity& main = mostly_across ? across : along;
  std::string text =
      Clause("jitter along the motion", along, "px", 3) + ", " + Clause("across", across, "px", 3) +
      "; the difference is " + (mostly_across ? "across" : "along") + " the motion (" +
      F(main.difference, 3) + " px [" + F(main.ci_low, 3) + ", " + F(main.ci_high, 3) + "]): ";
  if (mostly_across)
    text +=
        "position noise of the tracker's queue mean (events per queue and their spread over "
        "the ball, the sensor's event noise), not the output granularity";
  else
    text +=
        "the spacing/time granularity of the tracker's output (events per update, delta), "
        "not the position noise";
  return {{"text", text},
          {"evidence",
           {{"jitter_along", QuantityJson(along, "px")},
            {"jitter_across", QuantityJson(across, "px")}}}};
}

// Pauses at the entry (a hand holding the ball) and later (the ball stalling at the border).
json DiagnosePause(const Sets& s, const FidelityDiagnosisOptions& o) {
  const DiagnosisQuantity entry =
      Compare(s, PerTrack(&TrackMeasure::entry_pause_ms), o, o.seed + 41);
  const DiagnosisQuantity later =
      Compare(s, PerTrack(&TrackMeasure::later_pause_ms), o, o.seed + 42);
  auto held = [](const std::vector<TrackMeasure>& set) {
    int n = 0;
    for (const TrackMeasure& m : set) n += m.entry_pause_ms > kHoldMs;
    return n;
  };
  const int ha = held(s.synthetic), hb = held(s.recorded);
  std::string text = "longest pause in the first " + F(100 * kEntryShare, 0) + " % of points " +
                     Clause("", entry, "ms", 1) + "; " + std::to_string(hb) + " of " +
                     std::to_string(s.recorded.size()) + " recorded throws pause there > " +
                     F(kHoldMs, 0) + " ms against " + std::to_string(ha) + " of " +
                     std::to_string(s.synthetic.size()) + " synthetic";
  // which way the entry differs decides what to change in the scene's release
  const bool longer = entry.synthetic > entry.recorded;
  text += !Differs(entry, o.alpha) ? ": the entry matches"
          : longer ? ": the synthetic throws pause longer where they start: the scene's "
                     "throw_distribution.release approaches or holds too long"
                   : ": the hand holding the ball still before the throw (a scene's "
                     "throw_distribution.release)";
  text += "; later " + Clause("", later, "ms", 1) +
          (Differs(later, o.alpha) ? ": the ball stalling at the image edge, or the tracker "
                                     "losing it there"
                                   : "");
  return {{"text", text},
          {"entry_pause", QuantityJson(entry, "ms")},
          {"later_pause", QuantityJson(later, "ms")},
          {"held_recorded", hb},
          {"held_synthetic", ha}};
}

}  // namespace

void FidelityDiagnosisOptions::Validate() const {
  EVTRAJ_CHECK(alpha > 0 && alpha < 1, "FidelityDiagnosisOptions.alpha = ", alpha,
               ": expected in (0, 1)");
  EVTRAJ_CHECK(resamples >= 10, "FidelityDiagnosisOptions.resamples = ", resamples,
               ": expected >= 10");
  EVTRAJ_CHECK(level > 0 && level < 1, "FidelityDiagnosisOptions.level = ", level,
               ": expected in (0, 1)");
  EVTRAJ_CHECK(min_points >= 3, "FidelityDiagnosisOptions.min_points = ", min_points,
               ": expected >= 3");
}

TrackMeasure MeasureForDiagnosis(const Track& track, const FidelityDiagnosisOptions& o) {
  EVTRAJ_CHECK(!track.empty(), "MeasureForDiagnosis: empty track");
  TrackMeasure m;
  m.duration_s = (track.back().t_us - track.front().t_us) * 1e-6;
  const double e = o.border_margin_px;
  auto inside = [&](const TrackPoint& p) {
    return p.u_px >= e - 0.5 && p.u_px <= o.width_px - 0.5 - e && p.v_px >= e - 0.5 &&
           p.v_px <= o.height_px - 0.5 - e;
  };
  const auto first = std::find_if(track.begin(), track.end(), inside);
  const auto last = std::find_if(track.rbegin(), track.rend(), inside);
  m.entry_s = m.inside_s = m.exit_s = m.inside_u_speed_pxps = kNaN;
  if (first != track.end()) {
    m.entry_s = (first->t_us - track.front().t_us) * 1e-6;
    m.inside_s = (last->t_us - first->t_us) * 1e-6;
    m.exit_s = (track.back().t_us - last->t_us) * 1e-6;
    if (m.inside_s > 0) m.inside_u_speed_pxps = std::abs(last->u_px - first->u_px) / m.inside_s;
  }
  double path = 0, gaps = 0;
  for (size_t i = 1; i < track.size(); ++i) {
    path += std::hypot(track[i].u_px - track[i - 1].u_px, track[i].v_px - track[i - 1].v_px);
    const int64_t dt = track[i].t_us - track[i - 1].t_us;
    if (dt > kGapUs) gaps += dt * 1e-6;
    double& pause = i < kEntryShare * track.size() ? m.entry_pause_ms : m.later_pause_ms;
    pause = std::max(pause, dt * 1e-3);
  }
  double smooth = 0;
  std::optional<TrackPoint> prev;
  for (int64_t t = track.front().t_us; t <= track.back().t_us; t += kGapUs) {
    const std::optional<TrackPoint> p = InterpolateTrack(track, t);
    if (p && prev) smooth += std::hypot(p->u_px - prev->u_px, p->v_px - prev->v_px);
    if (p) prev = p;
  }
  const bool timed = m.duration_s > 0;
  m.path_speed_pxps = timed ? smooth / m.duration_s : kNaN;
  m.path_inflation = smooth > 0 ? path / smooth : kNaN;
  m.gap_share = timed ? gaps / m.duration_s : kNaN;
  // Savitzky–Golay residual (as ComputeJitterStats) split along/across the local direction
  const std::vector<double> w = SavitzkyGolayWeights(9, 2);
  const int h = 4;
  double along = 0, across = 0;
  int64_t n = 0;
  for (int i = h; i + h < static_cast<int>(track.size()); ++i) {
    double fu = 0, fv = 0;
    for (int j = -h; j <= h; ++j)
      fu += w[j + h] * track[i + j].u_px, fv += w[j + h] * track[i + j].v_px;
    double du = track[i + 1].u_px - track[i - 1].u_px, dv = track[i + 1].v_px - track[i - 1].v_px;
    const double norm = std::hypot(du, dv);
    if (norm <= 0) continue;
    du /= norm, dv /= norm;
    const double ru = track[i].u_px - fu, rv = track[i].v_px - fv;
    along += (ru * du + rv * dv) * (ru * du + rv * dv);
    across += (ru * dv - rv * du) * (ru * dv - rv * du);
    ++n;
  }
  m.jitter_along_px = n > 0 ? std::sqrt(along / n) : kNaN;
  m.jitter_across_px = n > 0 ? std::sqrt(across / n) : kNaN;
  if (track.size() >= 2) {
    const std::vector<int64_t> bounces = FindBouncesUs(track);
    m.arcs = MeasureArcs(track, bounces);
    for (int64_t t : bounces) m.bounces.push_back(MeasureBounce(track, t));
    const TrajectoryFidelity f = MeasureFidelity(track);
    if (f.fall_rise_gravity.size() == f.fall_rise_u_speed.size()) {
      m.fall_rise_gravity = f.fall_rise_gravity;
      m.fall_rise_u_speed = f.fall_rise_u_speed;
    }
  }
  return m;
}

DiagnosisQuantity CompareSamples(const std::vector<double>& synthetic,
                                 const std::vector<double>& recorded,
                                 const FidelityDiagnosisOptions& o, uint64_t rng_seed) {
  const std::vector<double> a = Finite(synthetic), b = Finite(recorded);
  DiagnosisQuantity q;
  q.n_synthetic = a.size();
  q.n_recorded = b.size();
  q.synthetic = Median(a);
  q.recorded = Median(b);
  q.difference = q.synthetic - q.recorded;
  q.ci_low = q.ci_high = kNaN;
  q.ks_p = KsTwoSample(a, b).p_value;
  if (a.empty() || b.empty()) return q;
  // percentile bootstrap of the difference of medians, each set resampled on its own
  Rng rng(rng_seed);
  std::vector<double> boot, ra(a.size()), rb(b.size());
  for (int r = 0; r < o.resamples; ++r) {
    for (double& x : ra) x = a[rng.Below(a.size())];
    for (double& x : rb) x = b[rng.Below(b.size())];
    boot.push_back(Median(ra) - Median(rb));
  }
  std::sort(boot.begin(), boot.end());
  q.ci_low = QuantileSorted(boot, (1 - o.level) / 2);
  q.ci_high = QuantileSorted(boot, 1 - (1 - o.level) / 2);
  return q;
}

// The falling half of an arc less curved than the rising one: against the horizontal row (drag
// and motion in depth lower both alike), their co-variation over the recorded arcs, and the
// recorded ratio against the throws' file order.
json DiagnoseArcHalves(const Sets& s, const FidelityDiagnosisOptions& o) {
  auto arcs = [](const TrackMeasure& m, std::vector<double>* out) {
    out->insert(out->end(), m.fall_rise_gravity.begin(), m.fall_rise_gravity.end());
  };
  auto arcs_u = [](const TrackMeasure& m, std::vector<double>* out) {
    out->insert(out->end(), m.fall_rise_u_speed.begin(), m.fall_rise_u_speed.end());
  };
  const DiagnosisQuantity vertical = Compare(s, arcs, o, o.seed + 61);
  const DiagnosisQuantity horizontal = Compare(s, arcs_u, o, o.seed + 62);
  std::vector<double> rv, ru, order;
  for (size_t i = 0; i < s.recorded.size(); ++i)
    for (size_t k = 0; k < s.recorded[i].fall_rise_gravity.size(); ++k) {
      rv.push_back(s.recorded[i].fall_rise_gravity[k]);
      ru.push_back(s.recorded[i].fall_rise_u_speed[k]);
      order.push_back(static_cast<double>(i));
    }
  ThrowExcessOptions a;
  a.resamples = o.resamples;
  a.level = o.level;
  a.seed = o.seed;
  a.alpha = o.alpha;
  const RankAssociation covary = AssociateRanks(rv, ru, a, o.seed + 63);
  const Slope drift = BootstrapSlope(order, rv, o, o.seed + 64);
  // drag and motion in depth lower the two rows about alike (docs/calibration.md); a bias of
  // the tracker's mean along the motion lowers the vertical one most
  const double proportion = std::abs(horizontal.difference) > 0
                                ? std::abs(vertical.difference / horizontal.difference)
                                : kNaN;
  std::string text =
      Clause("falling / rising gravity", vertical, "") + "; " +
      Clause("horizontal speed", horizontal, "") +
      (Differs(horizontal, o.alpha) ? "" : ", which matches") +
      (std::isfinite(proportion) ? ": the vertical ratio differs " + F(proportion, 1) +
                                       " times as much as the horizontal one"
                                 : std::string()) +
      " (drag and motion in depth lower both about alike, a tracker mean biased "
      "along the motion the vertical most)";
  if (std::isfinite(covary.rho) && covary.p < o.alpha)
    text += "; across the recorded arcs the two co-vary (Spearman rho " + F(covary.rho) + " [" +
            F(covary.ci_low) + ", " + F(covary.ci_high) + "])";
  if (std::isfinite(drift.ci_low) && (drift.ci_low > 0 || drift.ci_high < 0))
    text += "; the recorded ratio drifts with the file order, " + F(10 * drift.value, 3) +
            " per 10 throws [" + F(10 * drift.ci_low, 3) + ", " + F(10 * drift.ci_high, 3) +
            "]: a property of the recording session (the ball, its lighting, the sensor's "
            "biases) more than of the throws";
  text +=
      "; no emulated effect bends the falling half alone (the ON/OFF balance comes nearest), "
      "and whether the mismatch costs transfer is the by-throw table's question";
  return {{"text", text},
          {"evidence",
           {{"falling_rising_gravity", QuantityJson(vertical, "")},
            {"falling_rising_horizontal_speed", QuantityJson(horizontal, "")},
            {"vertical_over_horizontal_difference", proportion},
            {"recorded_covariation",
             {{"rho", covary.rho},
              {"ci_low", covary.ci_low},
              {"ci_high", covary.ci_high},
              {"p", covary.p},
              {"arcs", covary.n}}},
            {"recorded_drift_per_throw",
             {{"unit", "ratio per throw of file order"},
              {"slope", drift.value},
              {"ci_low", drift.ci_low},
              {"ci_high", drift.ci_high}}}}}};
}

json DiagnoseFidelity(const std::vector<Track>& synthetic, const std::vector<Track>& recorded,
                      const json& table, const FidelityDiagnosisOptions& o) {
  o.Validate();
  Sets s;
  for (const Track& t : synthetic)
    if (static_cast<int>(t.size()) >= o.min_points)
      s.synthetic.push_back(MeasureForDiagnosis(t, o));
  for (const Track& t : recorded)
    if (static_cast<int>(t.size()) >= o.min_points) s.recorded.push_back(MeasureForDiagnosis(t, o));
  json out = json::object();
  if (s.synthetic.empty() || s.recorded.empty() || !table.contains("rows")) return out;
  for (const json& row : table["rows"]) {
    const std::string name = row["statistic"].get<std::string>();
    if (row["ks_p"].get<double>() >= o.alpha) continue;
    if (name == "duration")
      out[name] = DiagnoseDuration(s, o);
    else if (name == "raw rate" || name.starts_with("rate after"))
      out[name] = DiagnoseRate(s, table, o);
    else if (name == "bounce line y")
      out[name] = DiagnoseBounceLine(s, o);
    else if (name == "gravity per arc")
      out[name] = DiagnoseGravity(s, o);
    else if (name.starts_with("jitter"))
      out[name] = DiagnoseJitter(s, o);
    else if (name == "longest pause")
      out[name] = DiagnosePause(s, o);
    else if (name.starts_with("arc gravity, falling / rising half"))
      out[name] = DiagnoseArcHalves(s, o);
  }
  return out;
}

void AddFidelityDiagnosis(const std::vector<Track>& synthetic, const std::vector<Track>& recorded,
                          json* table, const FidelityDiagnosisOptions& options) {
  const json d = DiagnoseFidelity(synthetic, recorded, *table, options);
  for (json& row : (*table)["rows"]) {
    const std::string name = row["statistic"].get<std::string>();
    if (!d.contains(name)) continue;
    row["diagnosis"] = d[name];
    row["missing"] = d[name]["text"];
  }
}

}  // namespace evtraj::study
