// The extra vertical acceleration of each arc of flight (scene.h,
// ThrowDistribution::arc_acceleration_mps2): checked against the parabola of each arc, against the
// same throw drawn without it, and for the loader's errors.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../shared_data.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/scene/scene.h"
#include "evtraj/sim/simulator.h"

namespace evtraj::sim {
namespace {

using json = nlohmann::json;
using scene::Contact;

json CalibratedSceneJson() {
  return json::parse(ReadFile(testing::SourceDir() / "scenes" / "icub_table_calibrated.json"));
}

scene::SceneModel WithArcs(json arcs) {
  json j = CalibratedSceneJson();
  j["throw_distribution"]["arc_acceleration_mps2"] = std::move(arcs);
  return scene::ParseScene(j.dump(), "arcs.json");
}

// The vertical acceleration of a stretch of ground truth: twice the quadratic coefficient of the
// least-squares parabola z(t).
double FittedAcceleration(const std::vector<scene::BallState>& rows, size_t first, size_t last) {
  Eigen::MatrixXd a(last - first, 3);
  Eigen::VectorXd z(last - first);
  for (size_t i = first; i < last; ++i) {
    const double t = (rows[i].t_us - rows[first].t_us) * 1e-6;
    a.row(i - first) << 1, t, t * t;
    z(i - first) = rows[i].position_m.z();
  }
  return 2 * a.colPivHouseholderQr().solve(z)(2);
}

TEST(ArcAcceleration, EachArcFallsWithGravityLessItsOwnAcceleration) {
  const scene::SceneModel s = scene::ParseScene(CalibratedSceneJson().dump(), "plain.json");
  Rng rng(3);
  ThrowState t = DrawThrow(s, rng);
  ASSERT_TRUE(t[0].arc_acceleration_mps2.empty());
  // dropped from 0.3 m above the table centre, so it bounces in place
  t[0].position_m = s.table.top_center_m + Eigen::Vector3d(0, 0, s.balls[0].radius_m + 0.3);
  t[0].velocity_mps.setZero();
  t[0].arc_acceleration_mps2 = {1.2, -0.8, 2.0};  // arcs 0, 1, then 2 and after
  const auto rows = SimulateThrow(s, t, {false, false}).truth.rows;
  std::vector<size_t> bounces;
  for (size_t i = 0; i < rows.size(); ++i)
    if (rows[i].contact == Contact::kTable) bounces.push_back(i);
  ASSERT_GE(bounces.size(), 2u);
  const double g = s.physics.gravity_mps2;
  // the arcs away from their contacts (3 steps either side): semi-implicit Euler keeps the
  // quadratic coefficient of a constant acceleration exact, so the fit is exact to rounding
  const std::vector<std::pair<size_t, size_t>> arcs = {{0, bounces[0] - 3},
                                                       {bounces[0] + 3, bounces[1] - 3}};
  for (size_t k = 0; k < arcs.size(); ++k) {
    EXPECT_NEAR(FittedAcceleration(rows, arcs[k].first, arcs[k].second),
                -g + t[0].arc_acceleration_mps2[k], 1e-6)
        << "arc " << k;
  }
  if (bounces.size() >= 3) {
    EXPECT_NEAR(FittedAcceleration(rows, bounces[1] + 3, bounces[2] - 3), -g + 2.0, 1e-6);
  }

  // first impact after a fall of 0.3 m at g - a: sqrt(2 h / (g - 1.2)), within a step
  EXPECT_NEAR(rows[bounces[0]].t_us * 1e-6, std::sqrt(2 * 0.3 / (g - 1.2)), 2e-3);

  // without the extra acceleration the same throw falls at g and lands at sqrt(2 h / g)
  t[0].arc_acceleration_mps2.clear();
  const auto plain = SimulateThrow(s, t, {false, false}).truth.rows;
  size_t first_plain = 0;
  while (plain[first_plain].contact != Contact::kTable) ++first_plain;
  EXPECT_NEAR(plain[first_plain].t_us * 1e-6, std::sqrt(2 * 0.3 / g), 2e-3);
  EXPECT_NEAR(FittedAcceleration(plain, 0, first_plain - 3), -g, 1e-6);
}

TEST(ArcAcceleration, IsDrawnLastWithinItsBoundsAndRepeatsPerSeed) {
  const scene::SceneModel plain = scene::ParseScene(CalibratedSceneJson().dump(), "plain.json");
  const scene::SceneModel arcs =
      WithArcs({{"mean", 0.0}, {"std", 1.5}, {"min", -2.0}, {"max", 3.0}});
  ASSERT_TRUE(arcs.throw_distribution.has_arc_acceleration);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (uint64_t seed = 1; seed <= 200; ++seed) {
    Rng a(seed), b(seed), c(seed);
    const ThrowState without = DrawThrow(plain, a);
    const ThrowState with = DrawThrow(arcs, b);
    // drawn last: the throw and its bounces are those drawn without it
    EXPECT_EQ(with[0].position_m, without[0].position_m);
    EXPECT_EQ(with[0].velocity_mps, without[0].velocity_mps);
    EXPECT_EQ(with[0].bounce_restitution, without[0].bounce_restitution);
    EXPECT_EQ(with[0].bounce_tangential_loss, without[0].bounce_tangential_loss);
    EXPECT_TRUE(without[0].arc_acceleration_mps2.empty());
    ASSERT_EQ(with[0].arc_acceleration_mps2.size(), static_cast<size_t>(kDrawnBounces + 1));
    EXPECT_EQ(DrawThrow(arcs, c)[0].arc_acceleration_mps2, with[0].arc_acceleration_mps2);
    for (double x : with[0].arc_acceleration_mps2) {
      EXPECT_GE(x, -2.0);
      EXPECT_LE(x, 3.0);
      sum += x, sum2 += x * x, ++n;
    }
  }
  // a normal of std 1.5 truncated to [-2, 3]: mean 0.19, std 1.18 (integrated numerically);
  // 1800 draws give both to about +-0.06
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.19, 0.1);
  EXPECT_NEAR(sd, 1.18, 0.1);
}

std::string ErrorOf(json arcs) {
  try {
    WithArcs(std::move(arcs));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ArcAcceleration, OutOfRangeFieldsAreErrorsNamingThePath) {
  std::string m = ErrorOf({{"mean", 0.0}, {"std", 1.0}, {"min", -6.0}, {"max", 1.0}});
  EXPECT_NE(m.find("arcs.json: /throw_distribution/arc_acceleration_mps2/min"), std::string::npos)
      << m;
  m = ErrorOf({{"mean", 2.0}, {"std", 1.0}, {"min", -1.0}, {"max", 1.0}});
  EXPECT_NE(m.find("/arc_acceleration_mps2/mean"), std::string::npos) << m;
  EXPECT_NE(m.find("min <= mean <= max"), std::string::npos) << m;
  m = ErrorOf({{"mean", 0.0}, {"std", 1.0}, {"min", -1.0}});
  EXPECT_NE(m.find("/arc_acceleration_mps2/max"), std::string::npos) << m;
  m = ErrorOf({{"mean", 0.0}, {"std", 1.0}, {"min", -1.0}, {"max", 1.0}, {"spin", 1}});
  EXPECT_NE(m.find("spin"), std::string::npos) << m;
}

}  // namespace
}  // namespace evtraj::sim
