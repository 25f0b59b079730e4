#include "evtraj/core/track/track.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "event_file_test_util.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj {
namespace {

TEST(Track, WriteReadRoundTrip) {
  const testing::ScratchDir dir;
  const auto path = dir / "t.csv";
  Track track = {{0, 1.5, 2.25}, {1000, 3.125, -4.0}, {2000, 303.0, 239.5}};
  WriteTrack(path, track);
  const Track back = ReadTrack(path);
  ASSERT_EQ(back.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].t_us, track[i].t_us);
    EXPECT_DOUBLE_EQ(back[i].u_px, track[i].u_px);
    EXPECT_DOUBLE_EQ(back[i].v_px, track[i].v_px);
  }
}

TEST(Track, SelectsBallAndInView) {
  const testing::ScratchDir dir;
  const auto path = dir / "balls.csv";
  WriteFileAtomic(
      path, "t_us,ball,u_px,v_px,in_view\n0,0,1,1,1\n0,1,9,9,1\n1000,0,2,2,0\n2000,0,3,3,1\n");
  EXPECT_EQ(ReadTrack(path, 0).size(), 3u);
  EXPECT_EQ(ReadTrack(path, 1).size(), 1u);
  EXPECT_EQ(ReadTrack(path, 0, true).size(), 2u);
}

TEST(Track, ErrorsNameFileLineAndColumn) {
  const testing::ScratchDir dir;
  WriteFileAtomic(dir / "bad_number.csv", "t_us,u_px,v_px\n0,1,1\n1000,abc,2\n");
  try {
    ReadTrack(dir / "bad_number.csv");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad_number.csv:3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("u_px"), std::string::npos) << msg;
  }
  WriteFileAtomic(dir / "backwards.csv", "t_us,u_px,v_px\n1000,1,1\n500,1,1\n");
  EXPECT_THROW(ReadTrack(dir / "backwards.csv"), Error);
  WriteFileAtomic(dir / "no_col.csv", "t_us,u_px\n0,1\n");
  EXPECT_THROW(ReadTrack(dir / "no_col.csv"), Error);
  EXPECT_THROW(ReadTrack(dir / "missing.csv"), Error);
}

// u and v linear in t: interpolation must reproduce the line between irregularly spaced points.
TEST(InterpolateTrack, ReproducesAnAnalyticLine) {
  const auto u = [](double t) { return 3.0 + 0.002 * t; };
  const auto v = [](double t) { return 100.0 - 0.0007 * t; };
  Track track;
  for (int64_t t : {1000, 1700, 5000, 5001, 12'345, 20'000})
    track.push_back({t, u(static_cast<double>(t)), v(static_cast<double>(t))});
  for (int64_t t = 1000; t <= 20'000; t += 37) {
    const auto p = InterpolateTrack(track, t);
    ASSERT_TRUE(p.has_value()) << t;
    EXPECT_EQ(p->t_us, t);
    EXPECT_NEAR(p->u_px, u(static_cast<double>(t)), 1e-9) << t;
    EXPECT_NEAR(p->v_px, v(static_cast<double>(t)), 1e-9) << t;
  }
  // at a point's time: that point exactly
  for (const TrackPoint& q : track) {
    const auto p = InterpolateTrack(track, q.t_us);
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->u_px, q.u_px);
    EXPECT_EQ(p->v_px, q.v_px);
  }
}

TEST(InterpolateTrack, OutsideTheTrackIsNullopt) {
  const Track track = {{100, 1, 2}, {200, 3, 4}};
  EXPECT_FALSE(InterpolateTrack(track, 99).has_value());
  EXPECT_FALSE(InterpolateTrack(track, 201).has_value());
  EXPECT_FALSE(InterpolateTrack({}, 0).has_value());
  const auto mid = InterpolateTrack(track, 150);
  ASSERT_TRUE(mid.has_value());
  EXPECT_DOUBLE_EQ(mid->u_px, 2.0);
  EXPECT_DOUBLE_EQ(mid->v_px, 3.0);
  // one point: only its own time
  const Track one = {{50, 7, 8}};
  ASSERT_TRUE(InterpolateTrack(one, 50).has_value());
  EXPECT_EQ(InterpolateTrack(one, 50)->u_px, 7.0);
  EXPECT_FALSE(InterpolateTrack(one, 51).has_value());
}

TEST(InterpolateTrack, SharedTimestampGivesTheFirstPointAndSpansFromTheLast) {
  const Track track = {{0, 0, 0}, {100, 10, 0}, {100, 20, 0}, {200, 30, 0}};
  EXPECT_EQ(InterpolateTrack(track, 100)->u_px, 10.0);
  EXPECT_DOUBLE_EQ(InterpolateTrack(track, 50)->u_px, 5.0);
  EXPECT_DOUBLE_EQ(InterpolateTrack(track, 150)->u_px, 25.0);
}

TEST(InterpolateBetween, LinearAndEqualTimes) {
  const TrackPoint a{10, 1, -1}, b{30, 5, 3};
  const TrackPoint p = InterpolateBetween(a, b, 15);
  EXPECT_EQ(p.t_us, 15);
  EXPECT_DOUBLE_EQ(p.u_px, 2.0);
  EXPECT_DOUBLE_EQ(p.v_px, 0.0);
  EXPECT_EQ(InterpolateBetween(a, {10, 9, 9}, 10).u_px, 1.0);
}

}  // namespace
}  // namespace evtraj

namespace evtraj {
namespace {

TEST(SplitAtGaps, CutsOnlyWhereAStepExceedsTheGap) {
  const Track t = {{0, 0, 0}, {10, 1, 0}, {60, 2, 0}, {111, 3, 0}, {112, 4, 0}, {300, 5, 0}};
  // steps 10, 50 (= the gap: kept), 51, 1, 188
  const std::vector<Track> s = SplitAtGaps(t, 50);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].size(), 3u);
  EXPECT_EQ(s[1].size(), 2u);
  EXPECT_EQ(s[1].front().t_us, 111);
  ASSERT_EQ(s[2].size(), 1u);
  EXPECT_EQ(s[2].front().u_px, 5);
  const Track joined = JoinStretches(s);
  ASSERT_EQ(joined.size(), t.size());
  for (size_t i = 0; i < t.size(); ++i) EXPECT_EQ(joined[i].t_us, t[i].t_us);
  EXPECT_EQ(SplitAtGaps(t, 0).size(), 1u);
  EXPECT_EQ(SplitAtGaps(t, 1000).size(), 1u);
  EXPECT_TRUE(SplitAtGaps({}, 50).empty());
}

}  // namespace
}  // namespace evtraj
