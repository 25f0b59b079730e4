// The release before a throw (scene.h, ThrowDistribution::release): the hand brings the ball in,
// holds it still, then throws. Checked against the uniform-deceleration formula and against the
// same throw drawn without a release.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/simulator.h"

namespace evtraj::sim {
namespace {

using json = nlohmann::json;

json CalibratedSceneJson() {
  return json::parse(ReadFile(testing::SourceDir() / "scenes" / "icub_table_calibrated.json"));
}

scene::SceneModel WithRelease(json release) {
  json j = CalibratedSceneJson();
  j["throw_distribution"]["release"] = std::move(release);
  return scene::ParseScene(j.dump(), "release.json");
}

json Release(double probability, double hold_min_ms, double hold_max_ms) {
  return {{"probability", probability},
          {"approach_ms", 40},
          {"approach_speed_fraction", 0.5},
          {"hold_min_ms", hold_min_ms},
          {"hold_max_ms", hold_max_ms}};
}

TEST(Release, HoldsTheBallStillThenThrowsTheSameThrow) {
  const scene::SceneModel plain = scene::ParseScene(CalibratedSceneJson().dump(), "plain.json");
  const scene::SceneModel held = WithRelease(Release(1, 120, 120));
  Rng a(5), b(5);
  const ThrowState without = DrawThrow(plain, a);
  const ThrowState with = DrawThrow(held, b);
  // the release is drawn last: the throw itself is the one drawn without it
  ASSERT_EQ(with.size(), 1u);
  EXPECT_EQ(with[0].position_m, without[0].position_m);
  EXPECT_EQ(with[0].velocity_mps, without[0].velocity_mps);
  EXPECT_EQ(with[0].bounce_restitution, without[0].bounce_restitution);
  EXPECT_EQ(with[0].approach_us, 40'000);
  EXPECT_EQ(with[0].hold_us, 120'000);
  EXPECT_DOUBLE_EQ(with[0].approach_speed_mps, 0.5 * with[0].velocity_mps.norm());
  EXPECT_EQ(without[0].approach_us + without[0].hold_us, 0);

  const auto& r0 = SimulateThrow(plain, without).truth.rows;
  const auto& r1 = SimulateThrow(held, with).truth.rows;
  constexpr int64_t kPrefix = 160;  // steps of 1 ms: 40 approaching + 120 held
  ASSERT_EQ(plain.physics.step_us, 1000);
  ASSERT_EQ(r1.size(), r0.size() + kPrefix);
  // after the release: the same physics, 160 ms later
  for (size_t i = 0; i < r0.size(); ++i) {
    const auto &x = r0[i], &y = r1[i + kPrefix];
    ASSERT_EQ(y.t_us, x.t_us + kPrefix * 1000) << i;
    ASSERT_EQ(y.position_m, x.position_m) << i;
    ASSERT_EQ(y.velocity_mps, x.velocity_mps) << i;
    ASSERT_EQ(y.contact, x.contact) << i;
  }
  // held: still at the start position
  const Eigen::Vector3d start = with[0].position_m;
  for (int64_t k = 40; k < kPrefix; ++k) {
    EXPECT_EQ(r1[k].position_m, start) << k;
    EXPECT_EQ(r1[k].velocity_mps, Eigen::Vector3d::Zero()) << k;
    EXPECT_EQ(r1[k].t_us, k * 1000);
  }
  // approaching: along the launch direction, uniformly slower, distance left s (A - t)^2 / 2A
  const Eigen::Vector3d dir = with[0].velocity_mps.normalized();
  const double s = with[0].approach_speed_mps, A = 0.040;
  for (int64_t k = 0; k < 40; ++k) {
    const double t = k * 1e-3;
    const Eigen::Vector3d d = start - r1[k].position_m;
    EXPECT_NEAR(d.norm(), s * (A - t) * (A - t) / (2 * A), 1e-12) << k;
    EXPECT_NEAR(d.normalized().dot(dir), 1.0, 1e-9) << k;
    EXPECT_NEAR(r1[k].velocity_mps.norm(), s * (A - t) / A, 1e-12) << k;
    EXPECT_EQ(r1[k].contact, scene::Contact::kNone);
  }
}

// The hand lets go of a ball still moving: from 0.5 to 0.2 of the launch speed over 40 ms, then
// the physics at once (no hold). Distance still to go at t: v1 (A - t) + (v0 - v1) (A - t)^2 / 2A.
TEST(Release, AnEndSpeedSlowsTheApproachToItNotToRest) {
  json r = Release(0, 10, 10);
  r["approach_end_speed_fraction"] = 0.2;
  const scene::SceneModel moving = WithRelease(r);
  Rng a(7);
  const ThrowState with = DrawThrow(moving, a);
  const double v = with[0].velocity_mps.norm(), v0 = 0.5 * v, v1 = 0.2 * v, A = 0.040;
  EXPECT_DOUBLE_EQ(with[0].approach_end_speed_mps, v1);
  const auto& rows = SimulateThrow(moving, with).truth.rows;
  const Eigen::Vector3d start = with[0].position_m, dir = with[0].velocity_mps.normalized();
  for (int64_t k = 0; k < 40; ++k) {
    const double left = A - k * 1e-3;
    EXPECT_NEAR((start - rows[k].position_m).norm(), v1 * left + (v0 - v1) * left * left / (2 * A),
                1e-12)
        << k;
    EXPECT_NEAR(rows[k].velocity_mps.norm(), v1 + (v0 - v1) * left / A, 1e-12) << k;
    EXPECT_NEAR((start - rows[k].position_m).normalized().dot(dir), 1.0, 1e-9) << k;
  }
  // the approach's last step is 1 ms short of the start at about the end speed; the physics follows
  EXPECT_NEAR((start - rows[39].position_m).norm(), v1 * 1e-3 + (v0 - v1) * 1e-6 / (2 * A), 1e-12);
  EXPECT_EQ(rows[40].t_us, 40'000);
  EXPECT_EQ(rows[40].position_m, start);
  // out of range: a scene error naming the field
  r["approach_end_speed_fraction"] = 1.5;
  try {
    WithRelease(r);
    ADD_FAILURE() << "accepted an end speed fraction of 1.5";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("approach_end_speed_fraction"), std::string::npos)
        << e.what();
  }
}

TEST(Release, ItsProbabilityAndHoldsFollowTheScene) {
  const scene::SceneModel s = WithRelease(Release(0.3, 10, 500));
  Rng rng(11);
  constexpr int kDraws = 2000;
  int held = 0;
  double log_sum = 0;
  for (int i = 0; i < kDraws; ++i) {
    const BallThrow b = DrawThrow(s, rng)[0];
    ASSERT_EQ(b.approach_us, 40'000);  // every throw is brought in
    if (b.hold_us == 0) continue;
    ++held;
    EXPECT_GE(b.hold_us, 10'000);
    EXPECT_LE(b.hold_us, 500'000);
    log_sum += std::log(b.hold_us * 1e-3);
  }
  // binomial: 0.3 +- 4 standard deviations; log-uniform hold: mean log at the middle (+- 4 se)
  EXPECT_NEAR(static_cast<double>(held) / kDraws, 0.3, 4 * std::sqrt(0.3 * 0.7 / kDraws));
  const double log_sd = (std::log(500.0) - std::log(10.0)) / std::sqrt(12.0);
  EXPECT_NEAR(log_sum / held, (std::log(500.0) + std::log(10.0)) / 2, 4 * log_sd / std::sqrt(held));
}

TEST(Release, BadValuesNameTheField) {
  auto error = [](json release) {
    try {
      WithRelease(std::move(release));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(Release(1.5, 10, 20)).find("/throw_distribution/release/probability"),
            std::string::npos);
  EXPECT_NE(error(Release(0.5, 30, 20)).find("hold_min_ms"), std::string::npos);
  json missing = Release(0.5, 10, 20);
  missing.erase("approach_ms");
  EXPECT_NE(error(missing).find("approach_ms"), std::string::npos);
  json unknown = Release(0.5, 10, 20);
  unknown["hold_ms"] = 3;
  EXPECT_NE(error(unknown).find("hold_ms"), std::string::npos);
}

}  // namespace
}  // namespace evtraj::sim
