#include "evtraj/core/learn/windows.h"

#include <gtest/gtest.h>

#include <set>

#include "evtraj/core/util/error.h"

namespace evtraj {
namespace {

// Track k: point j at t = k*1000 + j*(1000 + 100 j) µs (irregular steps), u = 3k + j, v = 2j.
Track MakeTrack(int k, int n) {
  Track t;
  for (int j = 0; j < n; ++j) t.push_back({k * 1000 + j * (1000 + 100 * j), 3.0 * k + j, 2.0 * j});
  return t;
}

TEST(Windows, ShapesAndOneWindowPerNewSample) {
  const std::vector<Track> tracks = {MakeTrack(0, 30), MakeTrack(1, 9), MakeTrack(2, 10)};
  WindowOptions o;
  o.w_in = 5;
  o.w_out = 4;
  const WindowSet set = MakeWindows(tracks, o);
  // windows end at samples i = w_in .. n-1-w_out: 30-9 = 21, 9 points give none, 10 give one
  ASSERT_EQ(set.size(), 22u);
  EXPECT_EQ(set.inputs.size(), 22u * 5 * 3);
  EXPECT_EQ(set.targets.size(), 22u * 4 * 3);
  EXPECT_EQ(set.t_now_us.size(), 22u);
  EXPECT_EQ(set.trajectory.back(), 2);
  EXPECT_FALSE(set.normalized);
}

TEST(Windows, InputsCarryDtAndTargetsTimeOfArrival) {
  const Track track = MakeTrack(0, 40);
  WindowOptions o;
  o.w_in = 20;
  o.w_out = 15;
  const WindowSet set = MakeWindows({track}, o);
  ASSERT_EQ(set.size(), 40u - 35u);
  for (size_t w = 0; w < set.size(); ++w) {
    const size_t i = 20 + w;  // the current sample
    EXPECT_EQ(set.t_now_us[w], track[i].t_us);
    for (int k = 0; k < 20; ++k) {
      const size_t j = i - 19 + k;
      EXPECT_DOUBLE_EQ(set.input(w)[3 * k], static_cast<double>(j));
      EXPECT_DOUBLE_EQ(set.input(w)[3 * k + 1], 2.0 * j);
      // t_j - t_{j-1} = 1000 + 100 (2j - 1) µs
      EXPECT_DOUBLE_EQ(set.input(w)[3 * k + 2], (1000 + 100 * (2.0 * j - 1)) * 1e-3);
    }
    for (int k = 0; k < 15; ++k) {
      const size_t j = i + 1 + k;
      EXPECT_DOUBLE_EQ(set.target(w)[3 * k], static_cast<double>(j));
      EXPECT_DOUBLE_EQ(set.target(w)[3 * k + 2], (track[j].t_us - track[i].t_us) * 1e-3);
      EXPECT_GT(set.target(w)[3 * k + 2], 0);
    }
  }
}

TEST(Windows, NormalisationRoundTripAndStatistics) {
  std::vector<Track> tracks;
  for (int k = 0; k < 6; ++k) tracks.push_back(MakeTrack(k, 80));
  WindowSet set = MakeWindows(tracks, {});
  const WindowSet original = set;
  const Normalization n = ComputeNormalization(set);
  Normalize(set, n);
  EXPECT_TRUE(set.normalized);
  // normalised channels have mean 0 and std 1
  for (int c = 0; c < 3; ++c) {
    double sum = 0, sq = 0;
    const size_t points = set.inputs.size() / 3;
    for (size_t p = 0; p < points; ++p) sum += set.inputs[3 * p + c];
    for (size_t p = 0; p < points; ++p) sq += set.inputs[3 * p + c] * set.inputs[3 * p + c];
    EXPECT_NEAR(sum / points, 0, 1e-9);
    EXPECT_NEAR(sq / points, 1, 1e-9);
  }
  EXPECT_THROW(Normalize(set, n), Error);
  Denormalize(set);
  for (size_t i = 0; i < set.inputs.size(); ++i)
    ASSERT_NEAR(set.inputs[i], original.inputs[i], 1e-9);
  for (size_t i = 0; i < set.targets.size(); ++i)
    ASSERT_NEAR(set.targets[i], original.targets[i], 1e-9);
  EXPECT_THROW(Denormalize(set), Error);
  // predictions use the target channels
  std::vector<double> pred(original.targets.begin(), original.targets.begin() + 45 * 3);
  NormalizePredictions(pred, n);
  EXPECT_NEAR(pred[0], (original.targets[0] - n.target_mean[0]) / n.target_std[0], 1e-12);
  DenormalizePredictions(pred, n);
  for (size_t i = 0; i < pred.size(); ++i) ASSERT_NEAR(pred[i], original.targets[i], 1e-9);
  EXPECT_THROW(DenormalizePredictions(std::span<double>(pred.data(), 4), n), Error);
  // stored as JSON and read back
  const Normalization back = NormalizationFromJson(NormalizationToJson(n), "test");
  EXPECT_EQ(back.input_mean, n.input_mean);
  EXPECT_EQ(back.target_std, n.target_std);
  auto bad = NormalizationToJson(n);
  bad["target_std"][1] = 0;
  try {
    NormalizationFromJson(bad, "norm.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("norm.json: normalisation.target_std[1]"),
              std::string::npos)
        << e.what();
  }
}

TEST(Windows, FlipMirrorsX) {
  const Track t = {{0, 0, 5}, {10, 303, 6}, {20, 100.25, 7}};
  const Track f = FlipX(t, 304);
  EXPECT_DOUBLE_EQ(f[0].u_px, 303);
  EXPECT_DOUBLE_EQ(f[1].u_px, 0);
  EXPECT_DOUBLE_EQ(f[2].u_px, 202.75);
  EXPECT_DOUBLE_EQ(f[2].v_px, 7);
  EXPECT_EQ(f[2].t_us, 20);
  const Track ff = FlipX(f, 304);
  EXPECT_DOUBLE_EQ(ff[2].u_px, 100.25);
}

TEST(Windows, PaperSplitOfThrowsWithFlips) {
  // 250 throws -> 500 trajectories -> 470/20/10, split by throw, flips with their original
  std::vector<Track> throws;
  for (int k = 0; k < 250; ++k) throws.push_back(MakeTrack(k, 70));
  const Dataset d = BuildDataset(throws);
  EXPECT_EQ(d.split.train.size(), 235u);
  EXPECT_EQ(d.split.validation.size(), 10u);
  EXPECT_EQ(d.split.test.size(), 5u);
  auto ids = [](const WindowSet& s) {
    return std::set<int32_t>(s.trajectory.begin(), s.trajectory.end());
  };
  const auto train = ids(d.train), val = ids(d.validation), test = ids(d.test);
  EXPECT_EQ(train.size(), 470u);
  EXPECT_EQ(val.size(), 20u);
  EXPECT_EQ(test.size(), 10u);
  for (int32_t id : val) EXPECT_FALSE(train.count(id) || test.count(id));
  for (int32_t id : test) EXPECT_FALSE(train.count(id));
  // each throw's original (2k) and flip (2k+1) in the same split
  for (const auto* s : {&train, &val, &test})
    for (int32_t id : *s) EXPECT_TRUE(s->count(id ^ 1)) << id;
  // a flipped window mirrors its original
  const size_t per_track = 70 - 65;
  ASSERT_EQ(d.test.trajectory[0] + 1, d.test.trajectory[per_track]);
  EXPECT_DOUBLE_EQ(d.test.input(per_track)[0], 303 - d.test.input(0)[0]);
  EXPECT_DOUBLE_EQ(d.test.input(per_track)[1], d.test.input(0)[1]);
  // normalisation comes from the training split only and is shared
  const Normalization n = ComputeNormalization(d.train);
  EXPECT_EQ(d.validation.normalization.input_mean, n.input_mean);
  EXPECT_EQ(d.test.normalization.target_std, n.target_std);
  // flips centre the x mean on the image
  EXPECT_NEAR(n.input_mean[0], 151.5, 1e-9);
}

TEST(Windows, SplitIsSeededAndDeterministic) {
  SplitOptions o;
  const Split a = SplitThrows(100, o), b = SplitThrows(100, o);
  EXPECT_EQ(a.test, b.test);
  EXPECT_EQ(a.train, b.train);
  o.seed = 2;
  const Split c = SplitThrows(100, o);
  EXPECT_NE(a.train, c.train);
  EXPECT_EQ(c.train.size() + c.validation.size() + c.test.size(), 100u);
  o.train_fraction = 0.9;
  o.validation_fraction = 0.2;
  EXPECT_THROW(SplitThrows(10, o), Error);
}

}  // namespace
}  // namespace evtraj

namespace evtraj {
namespace {

// Throws as stretches: windows come from each stretch alone (none spans two) and keep the
// throw's ids; one stretch per throw is the plain BuildDataset, window for window.
TEST(Windows, StretchesOfAThrowAreWindowedApart) {
  const Track a = MakeTrack(0, 30);
  Track b = MakeTrack(1, 12);
  for (TrackPoint& p : b) p.t_us += a.back().t_us + 100'000;  // after a tracking loss
  std::vector<std::vector<Track>> throws(4);
  throws[0] = {a, b};  // 30 + 12 points, cut between them
  for (size_t k = 1; k < throws.size(); ++k) throws[k] = {MakeTrack(static_cast<int>(k) + 1, 20)};
  DatasetOptions o;
  o.windows.w_in = 5;
  o.windows.w_out = 4;
  Split split;
  split.train = {0, 1, 2};
  split.test = {3};
  const Dataset d = BuildDataset(throws, split, o);
  // throw 0: 21 + 3 windows (not 42 - 9 = 33 as one track), and as many for its flip
  size_t from_throw0 = 0;
  for (size_t i = 0; i < d.train.size(); ++i) {
    if (d.train.trajectory[i] / 2 != 0) continue;
    ++from_throw0;
    // every window's samples lie in one stretch
    const bool in_a = d.train.t_now_us[i] <= a.back().t_us;
    const double last_target_t = d.train.t_now_us[i] + d.train.target(i)[3 * 3 + 2] * 1e3;
    EXPECT_EQ(in_a, last_target_t <= static_cast<double>(a.back().t_us)) << "window " << i;
  }
  EXPECT_EQ(from_throw0, 2u * (21 + 3));
  std::vector<Track> whole;
  for (const auto& t : throws) whole.push_back(t.front());
  const Dataset plain = BuildDataset(whole, split, o);
  std::vector<std::vector<Track>> one(whole.size());
  for (size_t k = 0; k < whole.size(); ++k) one[k] = {whole[k]};
  const Dataset same = BuildDataset(one, split, o);
  EXPECT_EQ(same.train.inputs, plain.train.inputs);
  EXPECT_EQ(same.train.trajectory, plain.train.trajectory);
  EXPECT_EQ(same.test.targets, plain.test.targets);
}

TEST(ConcatWindows, AppendsWindowsShiftsIdsAndRenormalisesOnTheUnion) {
  WindowOptions o;
  o.w_in = 3;
  o.w_out = 2;
  Track a, b;
  for (int i = 0; i < 8; ++i) a.push_back({i * 1000, 1.0 * i, 0});
  for (int i = 0; i < 7; ++i) b.push_back({i * 2000, 100.0 + 3 * i, 50});
  const WindowSet wa = MakeWindows({a}, o), wb = MakeWindows({b, b}, o);
  const WindowSet all = ConcatWindows(wa, wb);
  ASSERT_EQ(all.size(), wa.size() + wb.size());
  EXPECT_EQ(all.inputs.size(), wa.inputs.size() + wb.inputs.size());
  EXPECT_EQ(all.trajectory.front(), 0);
  EXPECT_EQ(all.trajectory[wa.size()], 1);  // b's id 0 after a's 0
  EXPECT_EQ(all.trajectory.back(), 2);      // b's id 1
  EXPECT_EQ(all.input(wa.size())[0], wb.input(0)[0]);
  EXPECT_EQ(all.t_now_us.back(), wb.t_now_us.back());
  const Normalization n = ComputeNormalization(all);
  EXPECT_DOUBLE_EQ(all.normalization.input_mean[1], n.input_mean[1]);
  EXPECT_GT(all.normalization.input_mean[1], 0);  // b's v = 50 counts
  WindowSet other = MakeWindows({a}, {4, 2});
  EXPECT_THROW(ConcatWindows(wa, other), Error);
}

}  // namespace
}  // namespace evtraj
