#include "evtraj/study/excess_by_throw.h"

#include <gtest/gtest.h>

#include <cmath>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"
#include "per_throw_score.h"

namespace evtraj::study {
namespace {

using json = nlohmann::json;

TEST(SpearmanRho, MatchesTheClosedFormWithoutTiesAndAverageRanksWithTies) {
  // no ties: rho = 1 - 6 sum d^2 / (n (n^2 - 1)), here d = +-1 on all six: 1 - 36 / 210
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4, 5, 6}, {2, 1, 4, 3, 6, 5}), 1 - 36.0 / 210, 1e-12);
  // a monotone map of either side leaves it unchanged
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4, 5, 6}, {std::exp(2.0), std::exp(1.0), std::exp(4.0),
                                               std::exp(3.0), std::exp(6.0), std::exp(5.0)}),
              1 - 36.0 / 210, 1e-12);
  // ties: ranks (1.5, 1.5, 3, 4) against (1, 2, 3, 4), Pearson by hand: 4.5 / sqrt(4.5 * 5)
  EXPECT_NEAR(SpearmanRho({1, 1, 2, 3}, {1, 2, 3, 4}), 4.5 / std::sqrt(4.5 * 5), 1e-12);
  EXPECT_NEAR(SpearmanRho({1, 2, 3, 4}, {4, 3, 2, 1}), -1, 1e-12);
  // non-finite pairs are dropped; too few pairs or a constant side give NaN
  EXPECT_NEAR(SpearmanRho({1, NAN, 2, 3, 4}, {4, 0, 3, 2, 1}), -1, 1e-12);
  EXPECT_TRUE(std::isnan(SpearmanRho({1, 2}, {1, 2})));
  EXPECT_TRUE(std::isnan(SpearmanRho({1, 1, 1, 1}, {1, 2, 3, 4})));
  const RankAssociation constant = AssociateRanks({1, 1, 1, 1}, {1, 2, 3, 4}, {}, 1);
  EXPECT_TRUE(std::isnan(constant.rho) && std::isnan(constant.p));  // no test, not p = 1
  EXPECT_THROW(SpearmanRho({1, 2, 3}, {1, 2}), Error);
}

TEST(AssociateRanks, APerfectOrderingHasTheSmallestPAndAnIndependentOneNone) {
  ThrowExcessOptions o;
  o.resamples = 999;
  std::vector<double> x, y, noise;
  Rng rng(5);
  for (int i = 0; i < 30; ++i) {
    x.push_back(i);
    y.push_back(std::log(1.0 + i));  // monotone in x
    noise.push_back(rng.Normal());
  }
  const RankAssociation perfect = AssociateRanks(x, y, o, 1);
  EXPECT_EQ(perfect.n, 30u);
  EXPECT_DOUBLE_EQ(perfect.rho, 1);
  EXPECT_DOUBLE_EQ(perfect.ci_low, 1);
  EXPECT_DOUBLE_EQ(perfect.p, 1.0 / 1000);  // no permutation of 30 reaches |rho| = 1
  const RankAssociation none = AssociateRanks(x, noise, o, 1);
  EXPECT_LT(std::abs(none.rho), 0.4);
  EXPECT_GT(none.p, 0.05);
  EXPECT_LT(none.ci_low, 0);
  EXPECT_GT(none.ci_high, 0);
  // deterministic for a seed
  const RankAssociation again = AssociateRanks(x, noise, o, 1);
  EXPECT_EQ(again.p, none.p);
  EXPECT_EQ(again.ci_low, none.ci_low);
  o.resamples = 5;
  EXPECT_THROW(AssociateRanks(x, y, o, 1), Error);
}

TEST(HolmAdjust, StepsDownOverTheFiniteOnes) {
  const std::vector<double> p = HolmAdjust({0.01, 0.04, 0.03, NAN});
  EXPECT_NEAR(p[0], 0.03, 1e-15);  // 3 x 0.01
  EXPECT_NEAR(p[2], 0.06, 1e-15);  // 2 x 0.03
  EXPECT_NEAR(p[1], 0.06, 1e-15);  // 1 x 0.04, raised to the running max
  EXPECT_TRUE(std::isnan(p[3]));
  EXPECT_DOUBLE_EQ(HolmAdjust({0.5, 0.9})[1], 1);  // capped at 1
}

// A throw in the image: u from 300 px leftwards at 380 px/s, v falling from v0 (px) under 2300
// px/s^2 onto the line 138 px (restitution 0.85), a point every 4 ms with noise sigma (px).
Track Throw(double v0, double sigma, Rng& rng) {
  Track out;
  double v = v0, w = 0;
  for (int k = 0; 300 - 380 * k * 0.004 >= 0; ++k) {
    out.push_back(
        {k * 4000, 300 - 380 * k * 0.004 + sigma * rng.Normal(), v + sigma * rng.Normal()});
    w += 2300 * 0.004;
    v += w * 0.004;
    if (v > 138) {
      v = 138 - (v - 138);
      w = -0.85 * w;
    }
  }
  return out;
}

TEST(ExcessByThrow, FindsTheStatisticWhoseDistanceFromTheSyntheticMedianCosts) {
  // synthetic throws all start at v = 60; the recorded ones at 40..80, and a throw loses the
  // more the farther its start is from 60; their noise is drawn apart from the start
  Rng rng(11);
  std::vector<Track> synthetic, recorded;
  std::vector<double> excess;
  for (int i = 0; i < 20; ++i) synthetic.push_back(Throw(60, 0.1, rng));
  for (int i = 0; i < 40; ++i) {
    const double v0 = 40 + 40.0 * rng.Uniform();
    recorded.push_back(Throw(v0, rng.Uniform(0.05, 0.3), rng));
    excess.push_back(0.05 * std::abs(v0 - 60) + 0.02 * rng.Normal());
  }
  excess[3] = NAN;  // a throw not scored
  ThrowExcessOptions o;
  o.resamples = 999;
  const json e = ExcessByThrowJson(synthetic, recorded, excess, "A", "B", o);
  EXPECT_EQ(e["a"], "A");
  EXPECT_EQ(e["throws"], 39);
  auto row = [&](const std::string& name) -> const json& {
    for (const json& r : e["rows"])
      if (r["statistic"] == name) return r;
    ADD_FAILURE() << "no row " << name;
    static const json none;
    return none;
  };
  const json& start = row("first point v");
  EXPECT_NEAR(start["synthetic_median"].get<double>(), 60, 0.5);
  EXPECT_EQ(start["distance"]["throws"], 39);
  EXPECT_GT(start["distance"]["rho"].get<double>(), 0.9);
  EXPECT_TRUE(start["distance"]["associated"].get<bool>());
  // the value itself: the cost is symmetric about 60, so no monotone trend
  EXPECT_LT(std::abs(start["value"]["rho"].get<double>()), 0.4);
  EXPECT_FALSE(start["value"]["associated"].get<bool>());
  // the noise was drawn apart from the cost: its jitter row shows none after Holm
  const json& jitter = row("jitter (9-point Savitzky-Golay residual)");
  EXPECT_FALSE(jitter["value"]["associated"].get<bool>());
  EXPECT_FALSE(jitter["distance"]["associated"].get<bool>());
  EXPECT_GE(jitter["distance"]["p_holm"].get<double>(), jitter["distance"]["p"].get<double>());
  // every throw takes as long: a constant statistic is no test (rho and p NaN, null once
  // written), not p = 1
  EXPECT_TRUE(std::isnan(row("duration")["value"]["rho"].get<double>()));
  EXPECT_TRUE(std::isnan(row("duration")["value"]["p"].get<double>()));
  EXPECT_FALSE(row("duration")["value"]["associated"].get<bool>());
  EXPECT_EQ(row("duration")["value"]["throws"], 39);
  // deterministic
  EXPECT_EQ(ExcessByThrowJson(synthetic, recorded, excess, "A", "B", o).dump(), e.dump());
  EXPECT_THROW(ExcessByThrowJson(synthetic, recorded, {1, 2}, "A", "B", o), Error);
}

TEST(LogRatioPerThrow, DividesTheThrowsRmseAndLeavesTheUnscoredNaN) {
  json a = ScoreOf({2, 3, 4}), b = ScoreOf({1, 3, 8});
  const std::vector<double> r = LogRatioPerThrow(a, b, 4);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r[0], std::log(2.0), 1e-12);
  EXPECT_NEAR(r[1], 0, 1e-12);
  EXPECT_NEAR(r[2], std::log(0.5), 1e-12);
  EXPECT_TRUE(std::isnan(r[3]));                   // throw 3 was not scored
  EXPECT_THROW(LogRatioPerThrow(a, b, 2), Error);  // id 2 outside two tracks
}

}  // namespace
}  // namespace evtraj::study
