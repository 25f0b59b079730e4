#include "evtraj/core/learn/endpoint_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../shared_data.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/util/error.h"

namespace evtraj {
namespace {

// Hand-computed: 6 points at t = 0..5 ms ending at (10, 0); the point at 5 ms (elapsed fraction
// 1) joins the last fifth, the others fall one or two to a fifth by floor(5 t / 5 ms).
TEST(EndPointMetrics, HandComputedTrajectory) {
  Track track;
  for (int i = 0; i <= 5; ++i) track.push_back({i * 1000, 2.0 * i, 0});
  std::vector<EndPointPrediction> pred(6);
  pred[0] = {false, 0, 0, 0};   // unanswered: scored as (0, 0), 0 ms left -> 10 px, 5 ms
  pred[1] = {true, 10, 3, 4};   // 3 px, |4 - 4| = 0 ms
  pred[2] = {true, 14, 0, 1};   // 4 px, |1 - 3| = 2 ms
  pred[3] = {true, 10, 0, 2};   // 0 px, 0 ms
  pred[4] = {true, 10, -6, 3};  // 6 px, |3 - 1| = 2 ms
  pred[5] = {true, 10, 0, 0};   // 0 px, 0 ms
  const auto s = ScoreEndPointTrajectory(track, pred);
  EXPECT_EQ(s.points, 6u);
  EXPECT_EQ(s.answered, 5u);
  EXPECT_DOUBLE_EQ(s.mean_error_px, (10 + 3 + 4 + 0 + 6 + 0) / 6.0);
  EXPECT_DOUBLE_EQ(s.mean_time_left_error_ms, (5 + 0 + 2 + 0 + 2 + 0) / 6.0);
  const double px[5] = {10, 3, 4, 0, (6 + 0) / 2.0};
  const double ms[5] = {5, 0, 2, 0, (2 + 0) / 2.0};
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(s.part_error_px[k], px[k], 1e-12) << k;
    EXPECT_NEAR(s.part_time_left_error_ms[k], ms[k], 1e-12) << k;
  }
}

TEST(EndPointMetrics, SummaryMediansSkipEmptyParts) {
  EndPointTrajectoryScore a, b, c;
  a.mean_error_px = 1;
  b.mean_error_px = 2;
  c.mean_error_px = 10;
  a.part_error_px = {1, 1, 1, 1, 1};
  b.part_error_px = {2, NAN, 2, 2, 2};
  c.part_error_px = {10, 4, 10, 10, 10};
  for (auto* t : {&a, &b, &c}) t->part_time_left_error_ms = t->part_error_px;
  const EndPointTrajectoryScore all[3] = {a, b, c};
  const auto s = SummarizeEndPointScores(all);
  EXPECT_EQ(s.trajectories, 3u);
  EXPECT_DOUBLE_EQ(s.median_error_px, 2);
  EXPECT_DOUBLE_EQ(s.p90_error_px, 2 + 0.8 * 8);  // numpy: h = 0.9 * 2 = 1.8
  EXPECT_DOUBLE_EQ(s.part_median_error_px[0], 2);
  EXPECT_DOUBLE_EQ(s.part_median_error_px[1], 2.5);  // of {1, 4}: b has no point there
  EXPECT_DOUBLE_EQ(s.part_median_time_left_error_ms[1], 2.5);
}

TEST(EndPointMetrics, BadInputIsNamed) {
  Track track = {{0, 0, 0}, {1000, 1, 0}};
  std::vector<EndPointPrediction> one(1);
  EXPECT_THROW(ScoreEndPointTrajectory(track, one), Error);
  std::vector<EndPointPrediction> nan(2, {true, NAN, 0, 0});
  try {
    ScoreEndPointTrajectory(track, nan);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("prediction 0 is not finite"), std::string::npos);
  }
  EXPECT_THROW(SummarizeEndPointScores({}), Error);
}

// The figures of the peer's own predictions (columns 4-6) on the 69 recorded throws with
// >= 10 points: 30.1 px median, 50.6 px p90, fifths 44 / 27 / 24 / 30 / 20 px. The time-left
// error (332.8 ms median, predicted end time t - c4) was computed independently with a short
// Python script over the same files.
TEST(EndPointMetrics, ReproducesThePeersPublishedFigures) {
  EVTRAJ_REQUIRE_SHARED("recorded/trajectories");
  std::vector<std::vector<std::array<double, 3>>> peer;
  const auto tracks = ReadRecordedTrajectories(
      ::evtraj::testing::SharedDir() / "recorded" / "trajectories", nullptr, &peer);
  ASSERT_EQ(tracks.size(), peer.size());
  std::vector<EndPointTrajectoryScore> scores;
  for (size_t i = 0; i < tracks.size(); ++i) {
    ASSERT_EQ(tracks[i].size(), peer[i].size());
    if (tracks[i].size() < kEndPointMinPoints) continue;
    scores.push_back(ScoreEndPointTrajectory(tracks[i], PeerEndPointPredictions(peer[i])));
  }
  const auto s = SummarizeEndPointScores(scores);
  EXPECT_EQ(s.trajectories, 69u);
  EXPECT_NEAR(s.median_error_px, 30.1, 0.05);
  EXPECT_NEAR(s.p90_error_px, 50.6, 0.05);
  const double fifths[5] = {44, 27, 24, 30, 20};
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(s.part_median_error_px[k], fifths[k], 0.5) << k;
  EXPECT_NEAR(s.median_time_left_error_ms, 332.8, 0.1);
}

}  // namespace
}  // namespace evtraj
