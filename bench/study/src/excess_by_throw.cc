#include "evtraj/study/excess_by_throw.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "aggregate.h"
#include "evtraj/core/track/track_fidelity.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/quantile.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/study/fidelity_diagnosis.h"

namespace evtraj::study {

using json = nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Average ranks (1-based) of `x`, ties sharing the mean of their positions.
std::vector<double> Ranks(const std::vector<double>& x) {
  std::vector<size_t> order(x.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[a] < x[b]; });
  std::vector<double> rank(x.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && x[order[j + 1]] == x[order[i]]) ++j;
    for (size_t k = i; k <= j; ++k) rank[order[k]] = 0.5 * static_cast<double>(i + j) + 1;
    i = j + 1;
  }
  return rank;
}

double Pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : kNaN;
}

// Spearman's rho of pairs already known finite.
double RhoOfFinite(const std::vector<double>& x, const std::vector<double>& y) {
  return x.size() < 3 ? kNaN : Pearson(Ranks(x), Ranks(y));
}

// The pairs of x and y with both members finite.
std::pair<std::vector<double>, std::vector<double>> FinitePairs(const std::vector<double>& x,
                                                                const std::vector<double>& y,
                                                                const char* who) {
  EVTRAJ_CHECK(x.size() == y.size(), who, ": ", x.size(), " values against ", y.size());
  std::pair<std::vector<double>, std::vector<double>> out;
  for (size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      out.first.push_back(x[i]);
      out.second.push_back(y[i]);
    }
  return out;
}

double MedianOrNaN(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  return v.empty() ? kNaN : Median(v);
}

json AssociationJson(const RankAssociation& r, double p_holm, double alpha) {
  return {{"rho", r.rho},     {"ci_low", r.ci_low},           {"ci_high", r.ci_high}, {"p", r.p},
          {"p_holm", p_holm}, {"associated", p_holm < alpha}, {"throws", r.n}};
}

}  // namespace

void ThrowExcessOptions::Validate() const {
  EVTRAJ_CHECK(resamples >= 10, "ThrowExcessOptions.resamples = ", resamples, ": expected >= 10");
  EVTRAJ_CHECK(level > 0 && level < 1, "ThrowExcessOptions.level = ", level,
               ": expected in (0, 1)");
  EVTRAJ_CHECK(alpha > 0 && alpha < 1, "ThrowExcessOptions.alpha = ", alpha,
               ": expected in (0, 1)");
  EVTRAJ_CHECK(min_points >= 3, "ThrowExcessOptions.min_points = ", min_points, ": expected >= 3");
}

double SpearmanRho(const std::vector<double>& x, const std::vector<double>& y) {
  const auto [a, b] = FinitePairs(x, y, "SpearmanRho");
  return RhoOfFinite(a, b);
}

RankAssociation AssociateRanks(const std::vector<double>& x, const std::vector<double>& y,
                               const ThrowExcessOptions& o, uint64_t rng_seed) {
  o.Validate();
  const auto [a, b] = FinitePairs(x, y, "AssociateRanks");
  RankAssociation r;
  r.n = a.size();
  r.rho = RhoOfFinite(a, b);
  if (!std::isfinite(r.rho)) {
    r.rho = r.ci_low = r.ci_high = r.p = kNaN;
    return r;
  }
  Rng rng(rng_seed);
  std::vector<double> boot, ra(a.size()), rb(b.size());
  for (int k = 0; k < o.resamples; ++k) {
    for (size_t i = 0; i < a.size(); ++i) {
      const size_t j = rng.Below(a.size());
      ra[i] = a[j];
      rb[i] = b[j];
    }
    if (const double rho = RhoOfFinite(ra, rb); std::isfinite(rho)) boot.push_back(rho);
  }
  std::sort(boot.begin(), boot.end());
  r.ci_low = boot.empty() ? kNaN : QuantileSorted(boot, (1 - o.level) / 2);
  r.ci_high = boot.empty() ? kNaN : QuantileSorted(boot, (1 + o.level) / 2);
  // permutation of y against x: ranks of x fixed, y's shuffled (Fisher–Yates)
  const std::vector<double> rank_a = Ranks(a);
  std::vector<double> rank_b = Ranks(b);
  int as_large = 0;
  for (int k = 0; k < o.resamples; ++k) {
    for (size_t i = rank_b.size(); i > 1; --i) std::swap(rank_b[i - 1], rank_b[rng.Below(i)]);
    if (std::abs(Pearson(rank_a, rank_b)) >= std::abs(r.rho) - 1e-12) ++as_large;
  }
  r.p = (1.0 + as_large) / (1.0 + o.resamples);
  return r;
}

std::vector<double> HolmAdjust(const std::vector<double>& p) {
  std::vector<size_t> order;
  for (size_t i = 0; i < p.size(); ++i)
    if (std::isfinite(p[i])) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> out(p.size(), kNaN);
  const double m = static_cast<double>(order.size());
  double running = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    running = std::max(running, std::min(1.0, (m - static_cast<double>(k)) * p[order[k]]));
    out[order[k]] = running;
  }
  return out;
}

std::vector<ThrowStatistic> ThrowStatistics(const std::vector<Track>& tracks,
                                            const ThrowExcessOptions& o) {
  std::vector<ThrowStatistic> s = {
      {"duration", "s", {}},
      {"bounces seen", "", {}},
      {"bounce line y", "px", {}},
      {"gravity per arc (median of the throw's arcs)", "px/s^2", {}},
      {"apex ratio (median)", "", {}},
      {"arc gravity, falling / rising half (median)", "", {}},
      {"horizontal speed, falling / rising half (median)", "", {}},
      {"jitter (9-point Savitzky-Golay residual)", "px", {}},
      {"timing jitter", "px", {}},
      {"raw rate", "Hz", {}},
      {"raw spacing", "px", {}},
      {"longest pause", "ms", {}},
      {"first point u", "px", {}},
      {"first point v", "px", {}},
      {"highest point v (smallest image y)", "px", {}},
      {"image speed (path on a 10 ms grid over the duration)", "px/s", {}},
  };
  for (const Track& t : tracks) {
    if (static_cast<int>(t.size()) < o.min_points) {
      for (ThrowStatistic& x : s) x.values.push_back(kNaN);
      continue;
    }
    const TrajectoryFidelity f = MeasureFidelity(t);
    int64_t pause_us = 0;
    double top = t.front().v_px;
    for (size_t i = 1; i < t.size(); ++i) {
      pause_us = std::max(pause_us, t[i].t_us - t[i - 1].t_us);
      top = std::min(top, t[i].v_px);
    }
    const double values[] = {f.duration_s,
                             static_cast<double>(f.bounces),
                             f.bounce_line_px,
                             MedianOrNaN(f.gravity_pxps2),
                             MedianOrNaN(f.apex_ratio),
                             MedianOrNaN(f.fall_rise_gravity),
                             MedianOrNaN(f.fall_rise_u_speed),
                             f.jitter_px,
                             f.timing_jitter_px,
                             f.rate_hz,
                             f.spacing_px,
                             pause_us * 1e-3,
                             t.front().u_px,
                             t.front().v_px,
                             top,
                             MeasureForDiagnosis(t).path_speed_pxps};
    static_assert(std::size(values) == 16);
    for (size_t k = 0; k < s.size(); ++k) s[k].values.push_back(values[k]);
  }
  return s;
}

json ExcessByThrowJson(const std::vector<Track>& synthetic, const std::vector<Track>& recorded,
                       const std::vector<double>& excess, const std::string& a,
                       const std::string& b, const ThrowExcessOptions& o) {
  o.Validate();
  EVTRAJ_CHECK(excess.size() == recorded.size(), "ExcessByThrowJson: ", excess.size(),
               " excesses for ", recorded.size(), " recorded tracks");
  const std::vector<ThrowStatistic> rec = ThrowStatistics(recorded, o);
  const std::vector<ThrowStatistic> syn = ThrowStatistics(synthetic, o);
  std::vector<RankAssociation> value, distance;
  std::vector<double> medians, p;
  for (size_t k = 0; k < rec.size(); ++k) {
    const double m = MedianOrNaN(syn[k].values);
    std::vector<double> d(rec[k].values.size());
    for (size_t i = 0; i < d.size(); ++i) d[i] = std::abs(rec[k].values[i] - m);  // NaN stays
    medians.push_back(m);
    value.push_back(AssociateRanks(rec[k].values, excess, o, DeriveSeed(o.seed, 2 * k)));
    distance.push_back(AssociateRanks(d, excess, o, DeriveSeed(o.seed, 2 * k + 1)));
    p.push_back(value.back().p);
    p.push_back(distance.back().p);
  }
  const std::vector<double> holm = HolmAdjust(p);
  json rows = json::array();
  for (size_t k = 0; k < rec.size(); ++k)
    rows.push_back({{"statistic", rec[k].name},
                    {"unit", rec[k].unit},
                    {"synthetic_median", medians[k]},
                    {"value", AssociationJson(value[k], holm[2 * k], o.alpha)},
                    {"distance", AssociationJson(distance[k], holm[2 * k + 1], o.alpha)}});
  const auto scored =
      std::count_if(excess.begin(), excess.end(), [](double x) { return std::isfinite(x); });
  return {{"a", a}, {"b", b}, {"throws", scored}, {"rows", rows}};
}

std::vector<double> LogRatioPerThrow(const json& a_score, const json& b_score, size_t throws) {
  auto rmse = [&](const json& score) {
    const ClusterSums s = SumsFromJson(score.at("per_throw").at("spatial"));
    std::vector<double> out(throws, kNaN);
    for (size_t i = 0; i < s.size(); ++i) {
      EVTRAJ_CHECK(s.ids[i] >= 0 && static_cast<size_t>(s.ids[i]) < throws,
                   "LogRatioPerThrow: throw id ", s.ids[i], " outside the ", throws,
                   " recorded tracks");
      if (s.points[i] > 0) out[s.ids[i]] = std::sqrt(s.squared[i] / s.points[i]);
    }
    return out;
  };
  const std::vector<double> ra = rmse(a_score), rb = rmse(b_score);
  std::vector<double> out(throws, kNaN);
  for (size_t i = 0; i < throws; ++i)
    if (std::isfinite(ra[i]) && std::isfinite(rb[i]) && rb[i] > 0 && ra[i] > 0)
      out[i] = std::log(ra[i] / rb[i]);
  return out;
}

}  // namespace evtraj::study
