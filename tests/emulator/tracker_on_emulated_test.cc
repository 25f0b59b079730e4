// The ROI tracker (core) on events emulated from simulated default-scene throws, against the
// projected ground truth: the whole synthetic front end of the pipeline, checked end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

#include "../shared_data.h"
#include "evtraj/core/track/tracker.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/emulator/emulation.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/simulator.h"

namespace evtraj {
namespace {

// Tracker error (px) at each tracker output, against the ground-truth projection of ball 0
// interpolated at the output's time, while the ball is in view.
std::vector<double> TrackerErrors(const Track& track, const scene::GroundTruth& truth) {
  std::vector<const scene::BallState*> rows;
  for (const auto& r : truth.rows)
    if (r.ball == 0 && r.in_view) rows.push_back(&r);
  std::vector<double> errors;
  size_t k = 0;
  for (const TrackPoint& p : track) {
    while (k + 1 < rows.size() && rows[k + 1]->t_us < p.t_us) ++k;
    if (k + 1 >= rows.size() || rows[k]->t_us > p.t_us) continue;
    // in-view rows must be consecutive physics steps to interpolate between them
    if (rows[k + 1]->t_us - rows[k]->t_us > 1000) continue;
    const double a =
        static_cast<double>(p.t_us - rows[k]->t_us) / (rows[k + 1]->t_us - rows[k]->t_us);
    const double u = rows[k]->u_px + a * (rows[k + 1]->u_px - rows[k]->u_px);
    const double v = rows[k]->v_px + a * (rows[k + 1]->v_px - rows[k]->v_px);
    errors.push_back(std::hypot(p.u_px - u, p.v_px - v));
  }
  return errors;
}

TEST(TrackerOnEmulated, FollowsTheProjectedBallOnDefaultSceneThrows) {
  const scene::SceneModel scene =
      scene::LoadScene(testing::SourceDir() / "scenes" / "icub_table.json");
  emulator::EmulationOptions options;
  // The analytic renderer: the OSMesa one's oracle, and fast enough for a unit test.
  options.renderer = emulator::RendererKind::kAnalytic;
  std::vector<double> errors;
  double duration_s = 0;
  size_t points = 0;
  for (int64_t index : {0, 1, 2}) {
    const sim::Trajectory trajectory = sim::SimulateTrajectory(scene, /*global_seed=*/11, index);
    options.pixel.seed = DeriveSeed(11, index, 7);
    const emulator::EmulatedTrajectory emulated =
        emulator::EmulateTrajectory(scene, trajectory.result.truth, options);
    const TrackResult tracked = TrackEvents(emulated.events);
    ASSERT_GT(tracked.track.size(), 10u) << "throw " << index << ": the tracker found no target";
    const std::vector<double> e = TrackerErrors(tracked.track, emulated.truth);
    errors.insert(errors.end(), e.begin(), e.end());
    duration_s += (tracked.track.back().t_us - tracked.track.front().t_us) * 1e-6;
    points += tracked.track.size();
  }
  ASSERT_GT(errors.size(), 300u);
  double mean = 0;
  for (double e : errors) mean += e;
  mean /= errors.size();
  std::sort(errors.begin(), errors.end());
  const double p95 = errors[static_cast<size_t>(0.95 * (errors.size() - 1))];
  std::printf("tracker on emulated throws: mean %.2f px, p95 %.2f px, %zu points, %.0f Hz\n", mean,
              p95, errors.size(), points / duration_s);
  // Stated bounds (docs: a ball of ~10 px radius, the tracker lags by about half its FIFO):
  // measured 2.4 px mean and 4.9 px p95 over the ci study's 24 throws.
  EXPECT_LT(mean, 4.0);
  EXPECT_LT(p95, 8.0);
  // The raw tracker output is a fast, asynchronous signal (paper: 357 Hz on real data).
  EXPECT_GT(points / duration_s, 150.0);
}

// Longest time between two consecutive tracker outputs while the ball is in view.
int64_t LongestGapUs(const Track& track) {
  int64_t gap = 0;
  for (size_t i = 1; i < track.size(); ++i) gap = std::max(gap, track[i].t_us - track[i - 1].t_us);
  return gap;
}

// A ball held still makes no events, so the centre-of-mass tracker of the recorded data pauses
// by itself, as the recorded one does a few points into a throw (scene.h, release): nothing in
// the pipeline inserts the pause.
TEST(TrackerOnEmulated, AHeldBallPausesTheComTracker) {
  nlohmann::json j = nlohmann::json::parse(
      ReadFile(testing::SourceDir() / "scenes" / "icub_table_calibrated.json"));
  const scene::SceneModel plain = scene::ParseScene(j.dump(), "plain.json");
  j["throw_distribution"]["release"] = {{"probability", 1},
                                        {"approach_ms", 40},
                                        {"approach_speed_fraction", 0.5},
                                        {"hold_min_ms", 250},
                                        {"hold_max_ms", 250}};
  const scene::SceneModel held = scene::ParseScene(j.dump(), "held.json");
  emulator::EmulationOptions options;
  options.renderer = emulator::RendererKind::kAnalytic;
  options.pixel.seed = 3;
  TrackerOptions com;
  com.kind = TrackerKind::kCenterOfMass;
  // throw `index` of a data set of `s` (seed 5), emulated and tracked
  auto track = [&](const scene::SceneModel& s, int64_t index) {
    const scene::GroundTruth truth = sim::SimulateTrajectory(s, 5, index).result.truth;
    return TrackEvents(emulator::EmulateTrajectory(s, truth, options).events, com).track;
  };
  for (int64_t index : {0, 1}) {
    const Track without = track(plain, index);
    const Track with = track(held, index);
    ASSERT_GT(without.size(), 50u);
    ASSERT_GT(with.size(), 50u);
    std::printf(
        "throw %lld: longest COM tracker gap %.1f ms without a release, %.1f ms held 250 ms\n",
        static_cast<long long>(index), LongestGapUs(without) * 1e-3, LongestGapUs(with) * 1e-3);
    EXPECT_LT(LongestGapUs(without), 30'000) << "throw " << index;
    EXPECT_GT(LongestGapUs(with), 200'000) << "throw " << index;
    EXPECT_LT(LongestGapUs(with), 300'000) << "throw " << index;
  }
}

}  // namespace
}  // namespace evtraj
