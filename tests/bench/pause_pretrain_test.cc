// Tracker pauses for pretraining (pause_pretrain.h): positions kept, every delay a pause of the
// stated range, pause counts Poisson with the stated mean, durations log-uniform, deterministic.
#include "pause_pretrain.h"

#include <gtest/gtest.h>

#include <cmath>

#include "evtraj/core/util/error.h"
#include "evtraj/study/config.h"

namespace evtraj::study {
namespace {

// 200 samples 4 ms apart along a line.
Track Line() {
  Track t;
  for (int i = 0; i < 200; ++i) t.push_back({4000 * i, 10.0 + 2 * i, 50.0 + 0.5 * i});
  return t;
}

// The pauses AddTrackerPauses put into `line`, in ms, from the gaps that grew.
std::vector<double> PausesMs(const Track& line, const Track& paused) {
  std::vector<double> pauses;
  for (size_t i = 1; i < line.size(); ++i) {
    const int64_t extra = (paused[i].t_us - paused[i - 1].t_us) - (line[i].t_us - line[i - 1].t_us);
    if (extra != 0) pauses.push_back(extra / 1e3);
  }
  return pauses;
}

TEST(TrackerPauses, KeepPositionsAndOnlyDelay) {
  const Track line = Line();
  PauseOptions o;
  o.per_throw = 3;
  o.min_ms = 10;
  o.max_ms = 500;
  int with_pauses = 0;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    const Track p = AddTrackerPauses(line, o, seed);
    ASSERT_EQ(p.size(), line.size());
    EXPECT_EQ(p[0].t_us, line[0].t_us);
    for (size_t i = 0; i < line.size(); ++i) {
      EXPECT_EQ(p[i].u_px, line[i].u_px);
      EXPECT_EQ(p[i].v_px, line[i].v_px);
      EXPECT_GE(p[i].t_us, line[i].t_us);
    }
    // two pauses may fall on one sample: their sum is then in [2 min, 2 max]; most are single
    for (double ms : PausesMs(line, p)) {
      EXPECT_GE(ms, o.min_ms - 1e-3);
      EXPECT_LE(ms, 8 * o.max_ms);
    }
    with_pauses += !PausesMs(line, p).empty();
  }
  EXPECT_GT(with_pauses, 40);  // P(no pause) = e^-3 = 5 %
}

TEST(TrackerPauses, CountsArePoissonAndDurationsLogUniform) {
  const Track line = Line();
  PauseOptions o;
  o.per_throw = 1.5;
  o.min_ms = 10;
  o.max_ms = 1000;
  const int n = 4000;
  double total = 0, total2 = 0;
  int below_geometric_mean = 0, single = 0;
  for (uint64_t seed = 0; seed < n; ++seed) {
    const Track p = AddTrackerPauses(line, o, 1000 + seed);
    // the total delay over the number of pauses: count pauses by the total delay's pieces
    const std::vector<double> pauses = PausesMs(line, p);
    const double k = static_cast<double>(pauses.size());
    total += k;
    total2 += k * k;
    for (double ms : pauses) {
      if (ms <= o.max_ms) {
        ++single;
        below_geometric_mean += ms < std::sqrt(o.min_ms * o.max_ms);
      }
    }
  }
  // Poisson(1.5): mean 1.5 and variance 1.5 (pauses on one sample merge with chance ~1/200)
  const double mean = total / n, var = total2 / n - mean * mean;
  EXPECT_NEAR(mean, 1.5, 4 * std::sqrt(1.5 / n) + 0.02);
  EXPECT_NEAR(var, 1.5, 0.15);
  // log-uniform: half the pauses below the geometric mean of the range
  EXPECT_NEAR(static_cast<double>(below_geometric_mean) / single, 0.5, 0.03);
}

TEST(TrackerPauses, DeterministicAndOffAtZero) {
  const Track line = Line();
  PauseOptions o;
  const Track a = AddTrackerPauses(line, o, 7), b = AddTrackerPauses(line, o, 7);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].t_us, b[i].t_us);
  bool differs = false;
  for (uint64_t seed = 8; seed < 20 && !differs; ++seed) {
    const Track c = AddTrackerPauses(line, o, seed);
    for (size_t i = 0; i < a.size(); ++i) differs |= c[i].t_us != a[i].t_us;
  }
  EXPECT_TRUE(differs);
  o.per_throw = 0;
  const Track off = AddTrackerPauses(line, o, 7);
  for (size_t i = 0; i < line.size(); ++i) EXPECT_EQ(off[i].t_us, line[i].t_us);
  EXPECT_EQ(AddTrackerPauses(Track{{5, 1, 1}}, PauseOptions{}, 1).size(), 1u);
}

TEST(TrackerPauses, RejectsBadOptions) {
  PauseOptions o;
  o.min_ms = 0;
  EXPECT_THROW(AddTrackerPauses(Line(), o, 1), Error);
  o.min_ms = 20;
  o.max_ms = 10;
  EXPECT_THROW(AddTrackerPauses(Line(), o, 1), Error);
  o.max_ms = 30;
  o.per_throw = -1;
  EXPECT_THROW(AddTrackerPauses(Line(), o, 1), Error);
}

TEST(TrackerPauses, OffByDefaultAndSetByTheConfig) {
  const BenchConfig c = LoadBenchConfig(EVTRAJ_SOURCE_DIR "/bench/ci.json");
  EXPECT_EQ(PausesOf(c).per_throw, 0);  // no pause rows unless asked for
  EXPECT_NO_THROW(PausesOf(c).Validate());
  nlohmann::json j = c.ToJson();
  j["recorded"]["finetune"]["pauses"] = {
      {"per_throw", 1.5}, {"min_ms", 20}, {"max_ms", 400}, {"learning_rate", 0.003}};
  const BenchConfig on = ParseBenchConfig(j.dump(), "on.json", EVTRAJ_SOURCE_DIR "/bench");
  EXPECT_EQ(PausesOf(on).per_throw, 1.5);
  EXPECT_EQ(PausesOf(on).min_ms, 20);
  EXPECT_EQ(PausesOf(on).max_ms, 400);
  EXPECT_EQ(on.recorded.finetune_pause_learning_rate, 0.003);
  j["recorded"]["finetune"]["pauses"]["max_ms"] = 10;  // below min_ms
  EXPECT_THROW(ParseBenchConfig(j.dump(), "bad.json", EVTRAJ_SOURCE_DIR "/bench"), Error);
  j["recorded"]["finetune"]["pauses"] = {{"per_thorw", 1}};  // a typo is an error
  EXPECT_THROW(ParseBenchConfig(j.dump(), "typo.json", EVTRAJ_SOURCE_DIR "/bench"), Error);
}

}  // namespace
}  // namespace evtraj::study
