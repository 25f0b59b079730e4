#include "evtraj/core/learn/stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "evtraj/core/learn/metrics.h"
#include "evtraj/core/learn/windows.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"

namespace evtraj {
namespace {

// A ball dropped from h0 = 150 px above a table line at v = 200 px (image y down), g = 2000
// px/s², restitution 0.9, moving right at 100 px/s, sampled every `step_us`. Impacts at
// sqrt(2 h0 / g) = 387.3 ms, then after flights of 2 e^k v0 / g: 1084.4 ms, 1711.6 ms, ...
constexpr double kG = 2000, kH0 = 150, kE = 0.9;

std::vector<double> ImpactsMs(double until_s) {
  std::vector<double> impacts;
  double t = std::sqrt(2 * kH0 / kG), v = kG * t;
  while (t < until_s) {
    impacts.push_back(t * 1e3);
    v *= kE;
    t += 2 * v / kG;
  }
  return impacts;
}

Track Bouncing(double duration_s, int64_t step_us, double u0 = 20) {
  const std::vector<double> impacts = ImpactsMs(duration_s + 1);
  Track track;
  for (int64_t t_us = 0; t_us <= duration_s * 1e6; t_us += step_us) {
    const double t = t_us * 1e-6;
    double h;
    if (t * 1e3 < impacts[0]) {
      h = kH0 - 0.5 * kG * t * t;
    } else {
      size_t k = 0;
      while (k + 1 < impacts.size() && impacts[k + 1] <= t * 1e3) ++k;
      const double v = kG * impacts[0] * 1e-3 * std::pow(kE, static_cast<double>(k + 1));
      const double s = t - impacts[k] * 1e-3;
      h = v * s - 0.5 * kG * s * s;
    }
    track.push_back({t_us, u0 + 100 * t, 200 - h});
  }
  return track;
}

// A throw that rises to an apex and falls without reaching the table: no bounce anywhere.
Track Lob(double duration_s, int64_t step_us, double jitter_px = 0) {
  Track track;
  for (int64_t t_us = 0; t_us <= duration_s * 1e6; t_us += step_us) {
    const double t_ms = t_us * 1e-3;
    const double j = jitter_px * std::sin(t_us * 0.0137);
    track.push_back({t_us, 10 + 0.1 * t_ms + j, 150 - 0.5 * t_ms + 0.0005 * t_ms * t_ms + j});
  }
  return track;
}

// Windows of each throw and of its flip, ids 2 · throw + flip as BuildDataset numbers them.
WindowSet TestSet(const std::vector<Track>& throws) {
  std::vector<Track> tracks;
  std::vector<int32_t> ids;
  for (size_t i = 0; i < throws.size(); ++i) {
    tracks.push_back(throws[i]);
    ids.push_back(static_cast<int32_t>(2 * i));
    tracks.push_back(FlipX(throws[i]));
    ids.push_back(static_cast<int32_t>(2 * i + 1));
  }
  return MakeWindows(tracks, {}, ids);
}

// Predictions = targets + a deterministic perturbation growing with the horizon.
std::vector<double> Perturbed(const WindowSet& set, uint64_t seed, double scale = 1.0) {
  Rng rng(seed);
  std::vector<double> p = set.targets;
  for (size_t i = 0; i < p.size(); ++i) {
    const double k = static_cast<double>((i / 3) % static_cast<size_t>(set.w_out));
    p[i] += scale * (1 + 0.1 * k) * rng.Normal();
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Per-window errors

TEST(WindowErrors, AggregateIsComputeErrorsExactlyAndSubsetsPoolTheirWindows) {
  const Track a = Bouncing(2.0, 10'000), b = Lob(1.2, 7'000);
  const WindowSet set = MakeWindows({a, b}, {});
  ASSERT_GT(set.size(), 50u);
  const std::vector<double> pred = Perturbed(set, 3);
  const PredictionErrors whole = ComputeErrors(set, pred);
  const WindowErrors e = ComputeWindowErrors(set, pred);
  ASSERT_EQ(e.size(), set.size());
  EXPECT_EQ(e.points, set.w_out);
  const PredictionErrors agg = AggregateErrors(e);
  // bit for bit: ComputeErrors is built on the per-window sums
  EXPECT_EQ(agg.spatial_rmse_px, whole.spatial_rmse_px);
  EXPECT_EQ(agg.temporal_rmse_ms, whole.temporal_rmse_ms);
  EXPECT_EQ(agg.final_spatial_rmse_px, whole.final_spatial_rmse_px);
  EXPECT_EQ(agg.final_temporal_rmse_ms, whole.final_temporal_rmse_ms);
  EXPECT_EQ(agg.windows, whole.windows);

  // an independent, point-by-point RMSE over a subset agrees with the aggregate of that subset
  std::vector<size_t> odd;
  double sq = 0, sq_t = 0, fin = 0;
  for (size_t w = 1; w < set.size(); w += 2) {
    odd.push_back(w);
    for (int k = 0; k < set.w_out; ++k) {
      const double* t = set.target(w) + 3 * k;
      const double* p = pred.data() + (w * set.w_out + k) * 3;
      const double d2 = (p[0] - t[0]) * (p[0] - t[0]) + (p[1] - t[1]) * (p[1] - t[1]);
      sq += d2;
      sq_t += (p[2] - t[2]) * (p[2] - t[2]);
      if (k == set.w_out - 1) fin += d2;
    }
  }
  const PredictionErrors sub = AggregateErrors(e, odd);
  const double points = static_cast<double>(odd.size()) * set.w_out;
  EXPECT_NEAR(sub.spatial_rmse_px, std::sqrt(sq / points), 1e-12);
  EXPECT_NEAR(sub.temporal_rmse_ms, std::sqrt(sq_t / points), 1e-12);
  EXPECT_NEAR(sub.final_spatial_rmse_px, std::sqrt(fin / odd.size()), 1e-12);
  EXPECT_EQ(sub.windows, odd.size());
  EXPECT_EQ(AggregateErrors(e, std::vector<size_t>{}).windows, 0u);
  const std::vector<size_t> bad = {set.size()};
  EXPECT_THROW(AggregateErrors(e, bad), Error);
}

TEST(WindowErrors, PerThrowSumsPoolToTheOverallFigure) {
  const WindowSet set = TestSet({Bouncing(2.0, 10'000), Lob(1.2, 7'000), Bouncing(1.6, 8'000, 50)});
  const std::vector<double> pred = Perturbed(set, 5);
  const WindowErrors e = ComputeWindowErrors(set, pred);
  const std::vector<int32_t> throw_of = ThrowOfWindows(set);
  const ClusterSums sums = ClusterErrors(e, ErrorMetric::kSpatialPx, throw_of);
  // a throw and its flip are one cluster
  EXPECT_EQ(sums.ids, (std::vector<int32_t>{0, 1, 2}));
  EXPECT_NEAR(sums.Rmse(), ComputeErrors(set, pred).spatial_rmse_px, 1e-12);
  const ClusterSums fin = ClusterErrors(e, ErrorMetric::kFinalTemporalMs, throw_of);
  EXPECT_NEAR(fin.Rmse(), ComputeErrors(set, pred).final_temporal_rmse_ms, 1e-12);
  // points: windows * w_out, or windows for the final-point metrics
  double windows = 0;
  for (double p : fin.points) windows += p;
  EXPECT_EQ(windows, static_cast<double>(set.size()));
  EXPECT_THROW(ClusterErrors(e, ErrorMetric::kSpatialPx, std::vector<int32_t>{0}), Error);
}

// ---------------------------------------------------------------------------------------------
// Window types

TEST(WindowTypes, FollowTheAnalyticImpacts) {
  const Track track = Bouncing(2.5, 10'000);
  const WindowSet set = MakeWindows({track}, {});  // 20 + 45 points at 10 ms: 640 ms per window
  const std::vector<WindowType> types = ClassifyWindows(set);
  ASSERT_EQ(types.size(), set.size());
  const std::vector<double> impacts = ImpactsMs(3.0);
  int checked[kWindowTypes] = {0, 0, 0};
  for (size_t w = 0; w < set.size(); ++w) {
    const double now = set.t_now_us[w] * 1e-3;
    const double start = now - 190, end = now + 450;
    bool ahead = false, in_input = false, ambiguous = false;
    for (double t : impacts) {
      // skip windows with an impact near an end (neighbourhood cut) or near now (grid step)
      if (std::abs(t - start) < 40 || std::abs(t - end) < 40 || std::abs(t - now) < 15) {
        ambiguous = true;
      }
      if (t > now && t <= end) ahead = true;
      if (t >= start && t <= now) in_input = true;
    }
    if (ambiguous) continue;
    const WindowType expected = ahead      ? WindowType::kBounceAhead
                                : in_input ? WindowType::kBounceInInput
                                           : WindowType::kFreeFlight;
    EXPECT_EQ(types[w], expected) << "window ending at " << now << " ms";
    ++checked[static_cast<int>(expected)];
  }
  EXPECT_GT(checked[static_cast<int>(WindowType::kBounceAhead)], 20);
  EXPECT_GT(checked[static_cast<int>(WindowType::kBounceInInput)], 3);
  // the window ending at 450 ms has the 387 ms impact behind it and the 1084 ms one beyond reach
  EXPECT_EQ(types[45 - 20], WindowType::kBounceInInput);
  EXPECT_EQ(types[20 - 20], WindowType::kBounceAhead);
}

TEST(WindowTypes, AnApexIsFreeFlightEvenWithJitterAndFlipsAndNormalisationChangeNothing) {
  const WindowSet lob = MakeWindows({Lob(1.5, 10'000, 1.0)}, {});
  ASSERT_GT(lob.size(), 10u);
  for (WindowType t : ClassifyWindows(lob)) EXPECT_EQ(t, WindowType::kFreeFlight);

  const Track track = Bouncing(2.5, 10'000);
  const WindowSet set = MakeWindows({track, FlipX(track)}, {});
  const std::vector<WindowType> types = ClassifyWindows(set);
  const size_t half = set.size() / 2;
  for (size_t w = 0; w < half; ++w) EXPECT_EQ(types[w], types[half + w]) << w;
  WindowSet normalised = set;
  Normalize(normalised, ComputeNormalization(set));
  EXPECT_EQ(ClassifyWindows(normalised), types);
  EXPECT_STREQ(WindowTypeName(WindowType::kBounceAhead), "bounce_ahead");
}

TEST(WindowTypes, SummaryByTypePartitionsTheWindows) {
  const WindowSet set = TestSet({Bouncing(2.5, 10'000), Lob(1.2, 7'000), Bouncing(1.6, 8'000, 50)});
  const std::vector<double> pred = Perturbed(set, 9);
  const WindowErrors e = ComputeWindowErrors(set, pred);
  BootstrapOptions b;
  b.resamples = 500;
  const ErrorStats s = SummarizeErrors(e, ThrowOfWindows(set), ClassifyWindows(set), b);
  EXPECT_EQ(s.overall.spatial_rmse_px, ComputeErrors(set, pred).spatial_rmse_px);
  EXPECT_EQ(s.throws, (std::vector<int32_t>{0, 1, 2}));
  size_t windows = 0;
  double pooled = 0;
  for (int t = 0; t < kWindowTypes; ++t) {
    windows += s.by_type[t].windows;
    pooled += s.by_type[t].windows * s.by_type[t].spatial_rmse_px * s.by_type[t].spatial_rmse_px;
    if (s.by_type[t].windows > 0) {
      EXPECT_NEAR(s.by_type_ci[t][0].estimate, s.by_type[t].spatial_rmse_px, 1e-12);
      EXPECT_LE(s.by_type_ci[t][0].lower, s.by_type_ci[t][0].upper);
    }
  }
  EXPECT_EQ(windows, set.size());
  EXPECT_NEAR(std::sqrt(pooled / set.size()), s.overall.spatial_rmse_px, 1e-9);
  // the lob has free-flight windows only; the two bouncing throws have all three types
  EXPECT_EQ(s.throws_by_type[static_cast<int>(WindowType::kFreeFlight)], 3u);
  EXPECT_EQ(s.throws_by_type[static_cast<int>(WindowType::kBounceAhead)], 2u);
  const nlohmann::json j = ErrorStatsToJson(s, true);
  EXPECT_EQ(j["windows"], set.size());
  EXPECT_TRUE(j["by_window_type"]["bounce_ahead"].contains("spatial_rmse_px"));
  EXPECT_EQ(j["per_throw"]["throw"].size(), 3u);
  EXPECT_EQ(j["spatial_rmse_px"]["throws"], 3u);
}

// ---------------------------------------------------------------------------------------------
// Bootstrap

// Cluster sums whose true pooled RMSE is 2: per-point MSE of cluster i ~ 4 · Exp(1) (skewed) or
// 4 · lognormal(σ = 0.5), independent of its 45 · (5..24) points.
ClusterSums SkewedClusters(Rng& rng, size_t n, bool lognormal = false) {
  ClusterSums s;
  for (size_t i = 0; i < n; ++i) {
    const double points = 45.0 * static_cast<double>(5 + rng.Below(20));
    s.ids.push_back(static_cast<int32_t>(i));
    s.points.push_back(points);
    s.squared.push_back(points * 4 *
                        (lognormal ? std::exp(rng.Normal(0, 0.5) - 0.125) : rng.Exponential(1.0)));
  }
  return s;
}

TEST(Bootstrap, IntervalsCoverTheTrueValueAtTheirLevel) {
  BootstrapOptions bca;
  BootstrapOptions percentile;
  percentile.method = IntervalMethod::kPercentile;
  int rmse_bca = 0, rmse_pct = 0, mean_bca = 0, mean_pct = 0;
  for (uint64_t c = 0; c < 100; ++c) {
    Rng rng(DeriveSeed(42, c));
    bca.seed = percentile.seed = c;
    // 60 throws: cluster bootstraps undercover with fewer (stats.h gives measured coverages)
    const ClusterSums s = SkewedClusters(rng, 60, /*lognormal=*/true);
    const Interval a = BootstrapRmse(s, bca), b = BootstrapRmse(s, percentile);
    rmse_bca += a.lower <= 2 && 2 <= a.upper;
    rmse_pct += b.lower <= 2 && 2 <= b.upper;
    EXPECT_LE(a.lower, a.estimate);
    EXPECT_GE(a.upper, a.estimate);
    std::vector<double> normal(30);
    for (double& x : normal) x = rng.Normal(10, 3);
    const Interval m = BootstrapMean(normal, bca), p = BootstrapMean(normal, percentile);
    mean_bca += m.lower <= 10 && 10 <= m.upper;
    mean_pct += p.lower <= 10 && 10 <= p.upper;
  }
  EXPECT_GE(rmse_bca, 90);
  EXPECT_GE(rmse_pct, 90);
  EXPECT_GE(mean_bca, 90);
  EXPECT_GE(mean_pct, 90);
  // and they are not vacuously wide
  EXPECT_LE(rmse_bca, 100);
  std::printf("coverage of 100 (95 %%): rmse bca %d, percentile %d; mean bca %d, percentile %d\n",
              rmse_bca, rmse_pct, mean_bca, mean_pct);
}

TEST(Bootstrap, IntervalsNarrowWithMoreThrowsAndAreSeeded) {
  double width_few = 0, width_many = 0;
  for (uint64_t c = 0; c < 10; ++c) {
    Rng rng(DeriveSeed(7, c));
    const Interval few = BootstrapRmse(SkewedClusters(rng, 15));
    const Interval many = BootstrapRmse(SkewedClusters(rng, 150));
    width_few += few.upper - few.lower;
    width_many += many.upper - many.lower;
    EXPECT_EQ(few.clusters, 15u);
  }
  // sqrt(10) ≈ 3.2 times narrower in expectation
  EXPECT_LT(width_many * 2, width_few);

  Rng rng(1);
  const ClusterSums s = SkewedClusters(rng, 20);
  const Interval a = BootstrapRmse(s), b = BootstrapRmse(s);
  EXPECT_EQ(a.lower, b.lower);
  EXPECT_EQ(a.upper, b.upper);
  BootstrapOptions other;
  other.seed = 2;
  EXPECT_NE(BootstrapRmse(s, other).lower, a.lower);
  EXPECT_NEAR(a.estimate, s.Rmse(), 1e-12);
}

TEST(Bootstrap, EdgeCasesAndErrors) {
  ClusterSums one;
  one.ids = {3};
  one.squared = {40};
  one.points = {10};
  const Interval i = BootstrapRmse(one);
  EXPECT_EQ(i.lower, 2.0);
  EXPECT_EQ(i.upper, 2.0);
  EXPECT_THROW(BootstrapRmse(ClusterSums{}), Error);
  EXPECT_THROW(BootstrapMean(std::vector<double>{}), Error);
  EXPECT_THROW(BootstrapMean(std::vector<double>{1, INFINITY}), Error);
  BootstrapOptions bad;
  bad.level = 1;
  EXPECT_THROW(BootstrapMean(std::vector<double>{1, 2}, bad), Error);
  bad = {};
  bad.resamples = 10;
  EXPECT_THROW(BootstrapMean(std::vector<double>{1, 2}, bad), Error);
  // constant data: a zero-width interval at the value
  const Interval c = BootstrapMean(std::vector<double>{5, 5, 5, 5});
  EXPECT_EQ(c.lower, 5.0);
  EXPECT_EQ(c.upper, 5.0);
}

TEST(Normal, QuantileInvertsTheCdf) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-11);
  EXPECT_NEAR(NormalQuantile(0.01), -2.326347874040841, 1e-13);
  EXPECT_NEAR(NormalCdf(1.959963984540054), 0.975, 1e-15);
  EXPECT_THROW(NormalQuantile(0), Error);
  EXPECT_THROW(NormalQuantile(1), Error);
}

// ---------------------------------------------------------------------------------------------
// Wilcoxon signed-rank

TEST(Wilcoxon, ExactPValuesMatchScipyAndTheTables) {
  // scipy.stats.wilcoxon docs (Darwin's paired plant heights): statistic 24, p 0.041259765625
  const std::vector<double> darwin = {6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75};
  const WilcoxonResult r = WilcoxonSignedRank(darwin);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.n, 15u);
  EXPECT_EQ(r.statistic, 24);
  EXPECT_EQ(r.w_plus, 96);
  EXPECT_DOUBLE_EQ(r.p_value, 0.041259765625);
  // all five positive: 2 / 2^5; scipy.stats.wilcoxon([1, 2, 3, 4, 5]) -> (0, 0.0625)
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(std::vector<double>{1, 2, 3, 4, 5}).p_value, 0.0625);
  // zeros are dropped (zero_method="wilcox")
  const WilcoxonResult z = WilcoxonSignedRank(std::vector<double>{0, 1, 2, 0, 3, 4, 5});
  EXPECT_EQ(z.n, 5u);
  EXPECT_DOUBLE_EQ(z.p_value, 0.0625);
  // T = 6 at n = 6: 2 · 14 / 64
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(std::vector<double>{1, 2, 3, 4, 5, -6}).p_value, 0.4375);
  // tabulated two-sided 5 % critical values: T <= 8 at n = 10, T <= 52 at n = 20
  auto ranks_with_negatives = [](int n, std::set<int> negative) {
    std::vector<double> d;
    for (int k = 1; k <= n; ++k) d.push_back(negative.count(k) ? -k : k);
    return d;
  };
  const WilcoxonResult t8 = WilcoxonSignedRank(ranks_with_negatives(10, {8}));
  EXPECT_EQ(t8.statistic, 8);
  EXPECT_DOUBLE_EQ(t8.p_value, 50.0 / 1024);
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(ranks_with_negatives(10, {9})).p_value, 66.0 / 1024);
  EXPECT_LT(WilcoxonSignedRank(ranks_with_negatives(20, {20, 19, 13})).p_value, 0.05);
  EXPECT_NEAR(WilcoxonSignedRank(ranks_with_negatives(20, {20, 19, 13})).p_value,
              0.04844093322753906, 1e-15);
  EXPECT_GT(WilcoxonSignedRank(ranks_with_negatives(20, {20, 19, 14})).p_value, 0.05);
  // sign symmetry
  std::vector<double> flipped = darwin;
  for (double& x : flipped) x = -x;
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(flipped).p_value, r.p_value);
  EXPECT_EQ(WilcoxonSignedRank(std::vector<double>{0, 0}).p_value, 1.0);
  EXPECT_THROW(WilcoxonSignedRank(std::vector<double>{1, NAN}), Error);
}

TEST(Wilcoxon, NormalApproximationWithTiesAndAboveTwentyFive) {
  // ties: |d| ranks 2, 2, 2, 4, 5.5, 5.5, 7, 8; T = W- = 2, mean 18,
  // var = 8·9·17/24 - ((27 - 3) + (8 - 2)) / 48 = 50.375; z = -16 / sqrt(50.375)
  const WilcoxonResult r = WilcoxonSignedRank(std::vector<double>{1, 1, -1, 2, 3, 3, 4, 5});
  EXPECT_FALSE(r.exact);
  EXPECT_EQ(r.statistic, 2);
  EXPECT_NEAR(r.z, -2.25430385176431, 1e-12);
  EXPECT_NEAR(r.p_value, 0.02417705919026827, 1e-12);
  // n = 30, no ties, 28..30 negative: T = 87, z = (87 - 232.5) / sqrt(2363.75)
  std::vector<double> d;
  for (int k = 1; k <= 30; ++k) d.push_back(k >= 28 ? -k : k);
  const WilcoxonResult big = WilcoxonSignedRank(d);
  EXPECT_FALSE(big.exact);
  EXPECT_NEAR(big.z, -2.992693376137092, 1e-12);
  EXPECT_NEAR(big.p_value, 0.002765274196991639, 1e-12);
  // at n = 25 the exact p and the normal one (mean 162.5, var 25·26·51/24) agree closely
  std::vector<double> e;
  for (int k = 1; k <= 25; ++k) e.push_back(k % 3 == 0 ? -k : k);
  const WilcoxonResult exact = WilcoxonSignedRank(e);
  EXPECT_TRUE(exact.exact);
  EXPECT_EQ(exact.statistic, 108);  // 3 + 6 + ... + 24
  const double z = (108 - 162.5) / std::sqrt(25.0 * 26 * 51 / 24);
  EXPECT_DOUBLE_EQ(exact.p_value, 0.14847958087921143);  // by enumeration in Python
  EXPECT_NEAR(exact.p_value, std::erfc(-z / std::sqrt(2.0)), 0.01);
}

// ---------------------------------------------------------------------------------------------
// Paired comparison and verdicts

// Two predictors on n throws: throw difficulty shared, each predictor's own noise; A's MSE is
// `ratio` times B's in expectation.
void PairedSums(Rng& rng, size_t n, double ratio, ClusterSums* a, ClusterSums* b) {
  *a = {};
  *b = {};
  for (size_t i = 0; i < n; ++i) {
    const double points = 45.0 * static_cast<double>(5 + rng.Below(20));
    const double difficulty = std::exp(rng.Normal(0, 0.5)) * 9;
    for (ClusterSums* s : {a, b}) {
      s->ids.push_back(static_cast<int32_t>(2 * i + 1));
      s->points.push_back(points);
    }
    a->squared.push_back(points * ratio * difficulty * std::exp(rng.Normal(0, 0.2)));
    b->squared.push_back(points * difficulty * std::exp(rng.Normal(0, 0.2)));
  }
}

TEST(Paired, DetectsAPlantedDifferenceAndNotANullOne) {
  BootstrapOptions o;
  o.resamples = 1000;
  int null_flagged = 0, planted_holds = 0, planted_reversed_when_swapped = 0;
  for (uint64_t c = 0; c < 100; ++c) {
    o.seed = c;
    Rng rng(DeriveSeed(99, c));
    ClusterSums a, b;
    PairedSums(rng, 20, 1.0, &a, &b);
    null_flagged += JudgeBetter(ComparePaired(a, b, o)) != Verdict::kNotResolved;
    PairedSums(rng, 20, 0.75, &a, &b);  // A's RMSE ≈ 13 % smaller
    planted_holds += JudgeBetter(ComparePaired(a, b, o)) == Verdict::kHolds;
    planted_reversed_when_swapped += JudgeBetter(ComparePaired(b, a, o)) == Verdict::kReversed;
  }
  std::printf("null flagged %d / 100, planted holds %d / 100, swapped reversed %d / 100\n",
              null_flagged, planted_holds, planted_reversed_when_swapped);
  EXPECT_LE(null_flagged, 10);  // 3.6 % over 1000 such cases
  EXPECT_GE(planted_holds, 90);
  EXPECT_GE(planted_reversed_when_swapped, 90);
}

TEST(Paired, FieldsAreConsistentAndFewThrowsResolveNothing) {
  Rng rng(5);
  ClusterSums a, b;
  PairedSums(rng, 12, 0.6, &a, &b);
  const PairedComparison c = ComparePaired(a, b);
  ASSERT_EQ(c.throws.size(), 12u);
  EXPECT_EQ(c.throws, a.ids);
  EXPECT_NEAR(c.rmse_difference.estimate, a.Rmse() - b.Rmse(), 1e-12);
  double mean = 0;
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_NEAR(c.difference[i], c.rmse_a[i] - c.rmse_b[i], 1e-15);
    mean += c.difference[i] / 12;
  }
  EXPECT_NEAR(c.mean_throw_difference.estimate, mean, 1e-12);
  EXPECT_GT(c.bootstrap_p, 0);
  EXPECT_LE(c.bootstrap_p, 1);
  const nlohmann::json j = ComparisonToJson(c, 0.05, true);
  EXPECT_EQ(j["verdict"], VerdictName(JudgeBetter(c)));
  EXPECT_EQ(j["per_throw"]["difference"].size(), 12u);
  // five throws cannot resolve anything at 5 %, however large the effect
  ClusterSums a5, b5;
  PairedSums(rng, 5, 0.1, &a5, &b5);
  EXPECT_EQ(JudgeBetter(ComparePaired(a5, b5)), Verdict::kNotResolved);
  EXPECT_STREQ(VerdictName(Verdict::kNotResolved), "not resolved at this scale");
  // different throws
  ClusterSums other = b;
  other.ids[0] = 1000;
  EXPECT_THROW(ComparePaired(a, other), Error);
  EXPECT_THROW(JudgeBetter(c, 0), Error);
}

// ---------------------------------------------------------------------------------------------
// k-fold by throw

TEST(KFold, PartitionsEveryFoldAndTestsEachThrowOnce) {
  KFoldOptions o;
  o.seed = 11;
  const std::vector<Split> folds = KFoldThrows(52, o);
  ASSERT_EQ(folds.size(), 5u);
  std::vector<int> tested(52, 0);
  for (const Split& s : folds) {
    std::vector<int32_t> all;
    for (const auto* part : {&s.train, &s.validation, &s.test}) {
      EXPECT_TRUE(std::is_sorted(part->begin(), part->end()));
      all.insert(all.end(), part->begin(), part->end());
    }
    std::sort(all.begin(), all.end());
    ASSERT_EQ(all.size(), 52u);
    for (int32_t i = 0; i < 52; ++i) EXPECT_EQ(all[i], i);  // disjoint and covering
    EXPECT_TRUE(s.test.size() == 10u || s.test.size() == 11u);
    EXPECT_EQ(s.validation.size(), 2u);  // round(52 · 0.04)
    for (int32_t i : s.test) ++tested[i];
  }
  for (int t : tested) EXPECT_EQ(t, 1);
  // deterministic for a seed, another seed another assignment
  const std::vector<Split> again = KFoldThrows(52, o);
  for (size_t f = 0; f < 5; ++f) {
    EXPECT_EQ(again[f].test, folds[f].test);
    EXPECT_EQ(again[f].validation, folds[f].validation);
  }
  o.seed = 12;
  EXPECT_NE(KFoldThrows(52, o)[0].test, folds[0].test);
  o.folds = 1;
  EXPECT_THROW(KFoldThrows(52, o), Error);
  o.folds = 5;
  EXPECT_THROW(KFoldThrows(4, o), Error);
}

TEST(KFold, GivenFoldsTestEachGroupAloneAndDrawValidationFromTheOthers) {
  // sessions of unequal size, in file order: fold f tests exactly session f's throws
  std::vector<int32_t> session;
  for (int32_t s = 0; s < 4; ++s)
    for (int32_t i = 0; i < 6 + 3 * s; ++i) session.push_back(s);
  KFoldOptions o;
  o.folds = 4;
  o.validation_fraction = 0.1;
  o.seed = 3;
  const std::vector<Split> folds = FoldsOf(session, o);
  ASSERT_EQ(folds.size(), 4u);
  for (size_t f = 0; f < 4; ++f) {
    std::vector<int32_t> expected;
    for (size_t i = 0; i < session.size(); ++i)
      if (session[i] == int32_t(f)) expected.push_back(int32_t(i));
    EXPECT_EQ(folds[f].test, expected) << f;
    EXPECT_EQ(folds[f].validation.size(), 4u);  // round(42 · 0.1)
    for (int32_t i : folds[f].validation) EXPECT_NE(session[size_t(i)], int32_t(f));
    EXPECT_EQ(folds[f].train.size() + folds[f].validation.size() + folds[f].test.size(),
              session.size());
  }
  // the shuffled k-fold is this with its own dealing: same splits from the same assignment
  const std::vector<Split> shuffled = KFoldThrows(42, o);
  std::vector<int32_t> dealt(42);
  for (size_t f = 0; f < 4; ++f)
    for (int32_t i : shuffled[f].test) dealt[size_t(i)] = int32_t(f);
  const std::vector<Split> again = FoldsOf(dealt, o);
  for (size_t f = 0; f < 4; ++f) {
    EXPECT_EQ(again[f].validation, shuffled[f].validation);
    EXPECT_EQ(again[f].train, shuffled[f].train);
  }
  session[5] = 4;  // outside 0..folds-1
  EXPECT_THROW(FoldsOf(session, o), Error);
  session[5] = 0;
  o.folds = 5;  // fold 4 would be empty
  EXPECT_THROW(FoldsOf(session, o), Error);
}

TEST(KFold, AThrowAndItsFlipShareTheirPartInEveryFold) {
  std::vector<Track> throws;
  for (int k = 0; k < 10; ++k) throws.push_back(Bouncing(0.8 + 0.05 * k, 10'000, 10.0 + k));
  KFoldOptions o;
  o.validation_fraction = 0.1;
  for (const Split& split : KFoldThrows(throws.size(), o)) {
    const Dataset d = BuildDataset(throws, split);
    auto ids = [](const WindowSet& s) {
      return std::set<int32_t>(s.trajectory.begin(), s.trajectory.end());
    };
    const std::set<int32_t> train = ids(d.train), validation = ids(d.validation),
                            test = ids(d.test);
    for (const auto* part : {&train, &validation, &test}) {
      for (int32_t id : *part) EXPECT_EQ(part->count(id ^ 1), 1u) << id;  // its pair is there
    }
    for (int32_t id : test) EXPECT_EQ(train.count(id) + validation.count(id), 0u);
    std::set<int32_t> test_throws;
    for (int32_t t : ThrowOfWindows(d.test)) test_throws.insert(t);
    EXPECT_EQ(std::vector<int32_t>(test_throws.begin(), test_throws.end()), split.test);
  }
  Split bad;
  bad.train = {0, 1, 1};
  EXPECT_THROW(BuildDataset(throws, bad), Error);
  bad.train = {0, 10};
  EXPECT_THROW(BuildDataset(throws, bad), Error);
}

// ---------------------------------------------------------------------------------------------
// Seeds

TEST(Seeds, MeanStdAndATolerance) {
  const SeedSummary s = SummarizeSeeds(std::vector<double>{3, 1, 4, 2});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, 1.2909944487358056, 1e-15);  // sample std (n - 1)
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_EQ(s.min, 1);
  EXPECT_EQ(s.max, 4);
  EXPECT_EQ(s.values, (std::vector<double>{3, 1, 4, 2}));
  // 3 · std · sqrt(1 + 1/4)
  EXPECT_NEAR(SeedTolerance(s), 4.330127018922194, 1e-12);
  // agreeing seeds: the floors
  const SeedSummary flat = SummarizeSeeds(std::vector<double>{10, 10, 10});
  EXPECT_DOUBLE_EQ(SeedTolerance(flat), 0.2);  // 2 % of 10
  SeedToleranceOptions o;
  o.relative_floor = 0;
  EXPECT_DOUBLE_EQ(SeedTolerance(flat, o), 0.05);
  EXPECT_EQ(SummarizeSeeds(std::vector<double>{7}).std, 0);
  EXPECT_THROW(SummarizeSeeds(std::vector<double>{}), Error);
  o.z = -1;
  EXPECT_THROW(SeedTolerance(s, o), Error);
  const nlohmann::json j = SeedSummaryToJson(s);
  EXPECT_EQ(j["per_seed"].size(), 4u);
  EXPECT_EQ(j["n"], 4u);
}

}  // namespace
}  // namespace evtraj
