#include "evtraj/sim/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../shared_data.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/dataset.h"

namespace evtraj::sim {
namespace {

using scene::Contact;
using scene::SceneModel;

SceneModel DefaultScene() {
  return scene::LoadScene(testing::SourceDir() / "scenes" / "icub_table.json");
}

// A ball at rest at `z_m` above the table centre, no spin.
ThrowState Drop(const SceneModel& s, double z_m) {
  BallThrow b;
  b.position_m = {s.table.top_center_m.x(), s.table.top_center_m.y(), z_m};
  return ThrowState(s.balls.size(), b);
}

constexpr StopRules kNoStop{false, false};

TEST(Simulator, FreeFallFollowsHalfGTSquared) {
  SceneModel s = DefaultScene();
  s.physics.max_duration_us = 300'000;
  const double z0 = 2.0;  // 1.2 m above the ball's resting height: no contact in 0.3 s
  const SimulatedThrow r = SimulateThrow(s, Drop(s, z0), kNoStop);
  const double g = s.physics.gravity_mps2;
  const double dt = s.physics.step_us * 1e-6;
  ASSERT_EQ(r.truth.rows.size(), 301u);
  for (const auto& row : r.truth.rows) {
    const double t = row.t_us * 1e-6;
    // Bullet integrates semi-implicit Euler (v then x), which lags h = g t^2 / 2 by g t dt / 2:
    // the stated tolerance, 1.5 mm at 0.3 s with the default 1 ms step.
    EXPECT_NEAR(row.position_m.z(), z0 - 0.5 * g * t * t, 0.5 * g * t * dt + 1e-9) << "t = " << t;
    EXPECT_NEAR(row.velocity_mps.z(), -g * t, 1e-9);
    EXPECT_EQ(row.contact, Contact::kNone);
  }
  EXPECT_EQ(r.table_bounces[0], 0);
}

struct Bounce {
  int64_t t_us;
  double launch_vz_mps;  // vertical speed just after the bounce
};

// Table bounces of ball 0 and the apex height (centre above its resting height) after each.
void Bounces(const SceneModel& s, const SimulatedThrow& r, std::vector<Bounce>& bounces,
             std::vector<double>& apex_m) {
  const double rest_z = s.table.top_center_m.z() + s.balls[0].radius_m;
  for (size_t i = 0; i < r.truth.rows.size(); ++i) {
    const auto& row = r.truth.rows[i];
    if (row.contact == Contact::kTable) {
      bounces.push_back({row.t_us, row.velocity_mps.z()});
      apex_m.push_back(0);
    }
    if (!apex_m.empty()) apex_m.back() = std::max(apex_m.back(), row.position_m.z() - rest_z);
  }
}

struct Materials {
  double ball_restitution;
  double table_restitution;
};

class BounceTest : public ::testing::TestWithParam<Materials> {};

// Vertical drop without spin: apex heights shrink by e^2 per bounce and the flight between two
// bounces lasts 2 v / g, where e = r_ball * r_table is Bullet's combined restitution.
TEST_P(BounceTest, ApexRatioIsESquaredAndFlightTimeIsTwoVOverG) {
  SceneModel s = DefaultScene();
  s.balls[0].restitution = GetParam().ball_restitution;
  s.table.restitution = GetParam().table_restitution;
  s.physics.max_duration_us = 2'000'000;
  const double e = GetParam().ball_restitution * GetParam().table_restitution;
  const double g = s.physics.gravity_mps2;
  const double h0 = 0.3;
  const SimulatedThrow r =
      SimulateThrow(s, Drop(s, s.table.top_center_m.z() + s.balls[0].radius_m + h0), kNoStop);
  std::vector<Bounce> bounces;
  std::vector<double> apex;
  Bounces(s, r, bounces, apex);
  ASSERT_GE(bounces.size(), 4u);
  // first impact at sqrt(2 h0 / g), within a step
  EXPECT_NEAR(bounces[0].t_us * 1e-6, std::sqrt(2 * h0 / g), 2e-3);
  const double impact_v = std::sqrt(2 * g * h0);
  EXPECT_NEAR(bounces[0].launch_vz_mps, e * impact_v, 0.02 * e * impact_v);
  EXPECT_NEAR(apex[0], e * e * h0, 0.03 * e * e * h0);
  for (size_t k = 0; k + 2 < bounces.size(); ++k) {
    // Ratio of consecutive apexes: 3% (the impact is resolved within one 1 ms step).
    EXPECT_NEAR(apex[k + 1] / apex[k], e * e, 0.03 * e * e) << "bounce " << k;
    const double flight_s = (bounces[k + 1].t_us - bounces[k].t_us) * 1e-6;
    // Flight time within two steps of 2 v / g.
    EXPECT_NEAR(flight_s, 2 * bounces[k].launch_vz_mps / g, 2e-3) << "bounce " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Restitutions, BounceTest,
                         ::testing::Values(Materials{0.88, 0.9}, Materials{0.9, 0.8},
                                           Materials{0.7, 1.0}));

TEST(Simulator, DrawThrowStaysInItsRanges) {
  const SceneModel s = DefaultScene();
  const auto& d = s.throw_distribution;
  Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    const ThrowState t = DrawThrow(s, rng);
    ASSERT_EQ(t.size(), 1u);
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(t[0].position_m[c], d.position_m.min[c]);
      EXPECT_LE(t[0].position_m[c], d.position_m.max[c]);
      EXPECT_GE(t[0].velocity_mps[c], d.velocity_mps.min[c]);
      EXPECT_LE(t[0].velocity_mps[c], d.velocity_mps.max[c]);
      EXPECT_GE(t[0].spin_radps[c], d.spin_radps.min[c]);
      EXPECT_LE(t[0].spin_radps[c], d.spin_radps.max[c]);
    }
  }
}

bool SameTruth(const scene::GroundTruth& a, const scene::GroundTruth& b) {
  if (a.rows.size() != b.rows.size()) return false;
  for (size_t i = 0; i < a.rows.size(); ++i) {
    const auto &x = a.rows[i], &y = b.rows[i];
    if (x.t_us != y.t_us || x.position_m != y.position_m || x.velocity_mps != y.velocity_mps ||
        x.orientation.coeffs() != y.orientation.coeffs() || x.contact != y.contact)
      return false;
  }
  return true;
}

TEST(Simulator, SameSeedSameTrajectoryOtherSeedOther) {
  const SceneModel s = DefaultScene();
  const Trajectory a = SimulateTrajectory(s, 42, 3);
  const Trajectory b = SimulateTrajectory(s, 42, 3);
  EXPECT_TRUE(SameTruth(a.result.truth, b.result.truth));
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.seed, DeriveSeed(42, 3, a.redraws));
  EXPECT_FALSE(SameTruth(a.result.truth, SimulateTrajectory(s, 43, 3).result.truth));
  EXPECT_FALSE(SameTruth(a.result.truth, SimulateTrajectory(s, 42, 4).result.truth));
}

// Every accepted throw of the default scene bounces 2-3 times on the table in view (counted
// again from the recorded rows) and looks like the recorded trajectories of
// ../shared/recorded: about 0.2-1.6 s in view at a few hundred px/s.
TEST(Simulator, DefaultSceneGivesTwoOrThreeBouncesInView) {
  const SceneModel s = DefaultScene();
  int redraws = 0;
  constexpr int kCount = 20;
  for (int i = 0; i < kCount; ++i) {
    const Trajectory t = SimulateTrajectory(s, 1, i);
    redraws += t.redraws;
    const TrajectoryInfo info = DescribeTrajectory(t.result.truth);
    ASSERT_EQ(info.bounces_in_view.size(), 1u);
    EXPECT_GE(info.bounces_in_view[0], 2) << "trajectory " << i;
    EXPECT_LE(info.bounces_in_view[0], 3) << "trajectory " << i;
    EXPECT_GT(info.duration_in_view_us, 200'000);
    EXPECT_LT(info.duration_in_view_us, 1'600'000);
    EXPECT_GT(info.mean_speed_pxps, 250);
    EXPECT_LT(info.mean_speed_pxps, 1000);
    // the ball starts out of view and flies in
    EXPECT_FALSE(t.result.truth.rows.front().in_view);
    // the ball ends out of view or off the table
    const auto& last = t.result.truth.rows.back();
    EXPECT_TRUE(!last.in_view || last.position_m.z() < s.table.top_center_m.z());
    // one row per step, times in microseconds
    for (size_t r = 0; r < t.result.truth.rows.size(); ++r)
      ASSERT_EQ(t.result.truth.rows[r].t_us, static_cast<int64_t>(r) * s.physics.step_us);
  }
  // The distribution is tuned: most first draws are accepted.
  EXPECT_LT(redraws, 3 * kCount);
}

TEST(Simulator, SeveralBallsAreSimulatedTogether) {
  SceneModel s = scene::LoadScene(testing::TestData("scenes/valid_two_balls.json"));
  s.physics.max_duration_us = 400'000;
  ThrowState t = Drop(s, 1.2);
  t[1].position_m.x() += 0.3;
  t[1].position_m.z() = 1.0;
  const SimulatedThrow r = SimulateThrow(s, t, kNoStop);
  ASSERT_EQ(r.truth.num_balls, 2);
  ASSERT_EQ(r.truth.rows.size(), 2u * 401);
  EXPECT_EQ(r.truth.rows[1].ball, 1);
  // The lower ball lands first: 0.225 m fall for ball 1 vs 0.42 m for ball 0.
  int64_t first_contact[2] = {-1, -1};
  for (const auto& row : r.truth.rows)
    if (row.contact == Contact::kTable && first_contact[row.ball] < 0)
      first_contact[row.ball] = row.t_us;
  ASSERT_GT(first_contact[0], 0);
  ASSERT_GT(first_contact[1], 0);
  EXPECT_NEAR(first_contact[1] * 1e-6, std::sqrt(2 * (1.0 - 0.775) / 9.81), 2e-3);
  EXPECT_LT(first_contact[1], first_contact[0]);
}

}  // namespace
}  // namespace evtraj::sim
