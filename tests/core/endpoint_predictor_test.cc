// Online end-point predictors: the path's exit by hand, the view estimated from end points, the
// ballistic baseline against analytic throws (closed-form end point), the seq2seq rollout's
// mechanics (when it answers, where it stops).
#include "evtraj/core/learn/endpoint_predictor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "endpoint_test_throws.h"
#include "evtraj/core/learn/seq2seq.h"
#include "evtraj/core/util/error.h"

namespace evtraj {
namespace {

TEST(EndPointPath, ExitInterpolatedOnTheBoundary) {
  const EndPointRegion r{5, 298, 0, 239};
  // from (10, 50): (8, 52, 2 ms) inside, (2, 58, 4 ms) outside: crosses x = 5 at s = 0.5.
  const double path[] = {8, 52, 2, 2, 58, 4, -10, 70, 6};
  const PathEnd e = FindPathEnd(r, 10, 50, path);
  EXPECT_TRUE(e.exited);
  EXPECT_DOUBLE_EQ(e.x_px, 5);
  EXPECT_DOUBLE_EQ(e.y_px, 55);
  EXPECT_DOUBLE_EQ(e.toa_ms, 3);
  // never leaves: its last point.
  const double inside[] = {8, 52, 2, 7, 53, 3};
  const PathEnd f = FindPathEnd(r, 10, 50, inside);
  EXPECT_FALSE(f.exited);
  EXPECT_DOUBLE_EQ(f.x_px, 7);
  EXPECT_DOUBLE_EQ(f.toa_ms, 3);
  // already outside: the sample itself, now.
  const PathEnd g = FindPathEnd(r, 4, 50, path);
  EXPECT_TRUE(g.exited);
  EXPECT_DOUBLE_EQ(g.x_px, 4);
  EXPECT_DOUBLE_EQ(g.toa_ms, 0);
  // a step leaving through the bottom and the left: the first boundary reached (y = 239 at
  // s = 0.3, before x = 5 at s = 0.5).
  const double corner[] = {0, 260, 10};
  const PathEnd c = FindPathEnd(r, 10, 230, corner);
  EXPECT_NEAR(c.x_px, 7, 1e-12);
  EXPECT_NEAR(c.y_px, 239, 1e-12);
  EXPECT_NEAR(c.toa_ms, 3, 1e-12);
}

TEST(EndPointRegion, InsetByTheMedianEndMargin) {
  const std::vector<Track> tracks = {{{0, 100, 100}, {1, 4, 100}},
                                     {{0, 100, 100}, {1, 6, 120}},
                                     {{0, 100, 100}, {1, 297, 100}}};  // 6 px from the right edge
  const EndPointRegion r = EstimateEndRegion(tracks);
  EXPECT_DOUBLE_EQ(r.x_min_px, 6);
  EXPECT_DOUBLE_EQ(r.x_max_px, 303 - 6);
  EXPECT_DOUBLE_EQ(r.y_max_px, 239 - 6);
  EXPECT_THROW(EstimateEndRegion({}), Error);
  EXPECT_THROW((EndPointRegion{5, 5, 0, 1}.Validate()), Error);
}

// After the last bounce the analytic throw is one parabola, which the fit with the true gravity
// extrapolates exactly: the exit at x = 5 is then within one sample step of the last tracked
// point (<= 4 ms, <= 1.8 px in x at these speeds).
TEST(BallisticEndPoint, ExactOnAnalyticThrowsAfterTheLastBounce) {
  int checked = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const testing::ThrowParams tp = testing::RandomThrow(seed);
    const Track track = testing::AnalyticThrow(tp);
    BallisticEndPointOptions o;
    o.ballistic.gravity_px_per_ms2 = tp.g / 2;  // the curvature b2 of y(t) = ... + b2 t²
    o.ballistic.table_line_px = tp.table;
    o.ballistic.restitution = tp.restitution;
    o.region = {tp.end_x, 298, 0, 239};
    BallisticEndPointPredictor predictor(o);
    const auto pred = PredictAlongTrack(predictor, track);
    ASSERT_EQ(pred.size(), track.size());
    EXPECT_FALSE(pred[0].valid);
    EXPECT_TRUE(pred[o.ballistic.min_fit_samples].valid);
    // the last bounce: the last local maximum of y (down).
    size_t last_bounce = 0;
    for (size_t i = 1; i + 1 < track.size(); ++i)
      if (track[i].v_px > track[i - 1].v_px && track[i].v_px >= track[i + 1].v_px) last_bounce = i;
    ASSERT_GT(last_bounce, 0u);
    const TrackPoint& end = track.back();
    for (size_t i = last_bounce + o.w_in + 2; i < track.size(); ++i) {
      ASSERT_TRUE(pred[i].valid);
      EXPECT_NEAR(pred[i].x_px, end.u_px, 2.0) << seed << " " << i;
      EXPECT_NEAR(pred[i].y_px, end.v_px, 2.0) << seed << " " << i;
      EXPECT_NEAR(pred[i].time_left_ms, (end.t_us - track[i].t_us) * 1e-3, 4.5) << seed << " " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

Seq2SeqModel RandomModel(double target_mean_x) {
  Seq2SeqModel m;
  m.shape.w_in = 4;
  m.shape.w_out = 3;
  m.shape.hidden_size = 5;
  m.params = InitParams(m.shape, 9);
  m.normalization.input_mean = {150, 100, 4};
  m.normalization.input_std = {50, 30, 2};
  m.normalization.target_mean = {target_mean_x, 100, 6};
  m.normalization.target_std = {1, 1, 1};
  return m;
}

Track Line(int n) {
  Track t;
  for (int i = 0; i < n; ++i) t.push_back({i * 4000, 200.0 - 2 * i, 80});
  return t;
}

TEST(RolloutEndPoint, AnswersFromWInPlusOneSamplesAndStopsAtMaxWindows) {
  const Seq2SeqModel m = RandomModel(150);  // predicted points stay near x = 150: never exits
  RolloutEndPointOptions o;
  o.region = {5, 298, 0, 239};
  o.max_windows = 7;
  RolloutEndPointPredictor p(m, o);
  const auto pred = PredictAlongTrack(p, Line(8));
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(pred[i].valid) << i;
  for (int i = 4; i < 8; ++i) EXPECT_TRUE(pred[i].valid) << i;
  EXPECT_EQ(p.last_windows(), 7);
  EXPECT_NEAR(pred[7].x_px, 150, 3);
  // 7 windows of 3 points: the path's last point is ~21 predicted steps ahead in time.
  EXPECT_GT(pred[7].time_left_ms, 0);
  EXPECT_THROW(p.Push(0, 1, 1), Error);  // time going back
}

TEST(RolloutEndPoint, ExitOnTheFirstPredictedStep) {
  const Seq2SeqModel m = RandomModel(-100);  // every predicted point far left of the view
  RolloutEndPointOptions o;
  o.region = {5, 298, 0, 239};
  RolloutEndPointPredictor p(m, o);
  AsyncPredictor reference(m);
  const Track line = Line(6);
  EndPointPrediction last;
  std::span<const PredictedPoint> ref;
  for (const TrackPoint& s : line) {
    last = p.Push(s.t_us, s.u_px, s.v_px);
    ref = reference.Push(s.t_us, s.u_px, s.v_px);
  }
  ASSERT_TRUE(last.valid);
  EXPECT_EQ(p.last_windows(), 1);
  // crossing of x = 5 between the last sample and the first predicted point.
  const TrackPoint& now = line.back();
  const double s = (5 - now.u_px) / (ref[0].x_px - now.u_px);
  EXPECT_NEAR(last.x_px, 5, 1e-9);
  EXPECT_NEAR(last.y_px, now.v_px + s * (ref[0].y_px - now.v_px), 1e-9);
  EXPECT_NEAR(last.time_left_ms, s * std::max(0.0, (ref[0].t_us - now.t_us) * 1e-3), 1e-9);
}

}  // namespace
}  // namespace evtraj
