// The study's paired comparison of two predictors (aggregate.h): the pooled RMSE difference and,
// beside it, the per-throw side, which a few throws with large errors cannot decide.
#include "aggregate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "evtraj/study/config.h"
#include "per_throw_score.h"

namespace evtraj::study {
namespace {

using json = nlohmann::json;

TEST(Compare, CountsThrowsOnEachSideWhereOneThrowDecidesThePooledRmse) {
  // A is 20 % better on 19 of 20 throws and far worse on one: the pooled RMSE favours B
  std::vector<double> a(20, 4.0), b(20, 5.0);
  a[7] = 30.0;
  const BenchConfig config;
  const json c = Compare("test", "a", ScoreOf(a), "b", ScoreOf(b), config);
  EXPECT_EQ(c["throws"], 20);
  EXPECT_GT(c["comparison"]["difference"]["value"].get<double>(), 0);  // pooled: A worse
  EXPECT_EQ(c["per_throw"]["a_better"], 19);
  EXPECT_EQ(c["per_throw"]["throws"], 20);
  EXPECT_NEAR(c["per_throw"]["median_ratio"].get<double>(), 0.8, 1e-12);
  EXPECT_NE(c["verdict"], "holds");
}

TEST(Compare, TheMedianRatioOfAnEvenCountIsTheMeanOfTheMiddleTwo) {
  const json c =
      Compare("test", "a", ScoreOf({1, 2, 3, 4}), "b", ScoreOf({2, 2, 2, 2}), BenchConfig{});
  EXPECT_EQ(c["per_throw"]["a_better"], 1);
  EXPECT_NEAR(c["per_throw"]["median_ratio"].get<double>(), (1.0 + 1.5) / 2, 1e-12);
}

TEST(Compare, OnASubsetEachSidesPooledRmseIsOverThoseThrowsOnly) {
  // throws 0 and 1 only: A's pooled RMSE sqrt((1 + 9) / 2), B's 2; throw 2 (A 30 px) is left out
  const std::vector<int32_t> only = {1, 0, 7};  // 7 is in neither score
  const json c =
      Compare("test", "a", ScoreOf({1, 3, 30}), "b", ScoreOf({2, 2, 2}), BenchConfig{}, &only);
  EXPECT_EQ(c["throws"], 2);
  EXPECT_NEAR(c["pooled_rmse_px"]["a"].get<double>(), std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(c["pooled_rmse_px"]["b"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(c["comparison"]["difference"]["value"].get<double>(), std::sqrt(5.0) - 2.0, 1e-12);
}

}  // namespace
}  // namespace evtraj::study
