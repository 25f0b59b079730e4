// The joint throw distribution of calibrated scenes (`throw_distribution.fitted_throws`): written
// by calibrate, validated by the scene loader, drawn by sim::DrawThrow with the fitted
// correlations, which independent ranges lose.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../shared_data.h"
#include "evtraj/calib/calibrate.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/sim/simulator.h"

namespace evtraj::calib {
namespace {

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const SampleStats sa = Describe(a), sb = Describe(b);
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - sa.mean) * (b[i] - sb.mean);
  return s / static_cast<double>(a.size() - 1) / (sa.stddev * sb.stddev);
}

// 300 fitted states from a known joint law: depth y and depth velocity vy with correlation -0.8,
// height z and vertical velocity vz with +0.9; e0 rises with vz; a second bounce for every third.
FittedDistributions KnownStates() {
  FittedDistributions d;
  Rng rng(5);
  for (int i = 0; i < 300; ++i) {
    const double a = rng.Normal(), b = rng.Normal(), c = rng.Normal(), e = rng.Normal();
    FittedDistributions::State s;
    s.position_m = {0.65, 0.34 + 0.03 * a, 1.1 + 0.05 * c};
    s.velocity_mps = {-2.1 + 0.2 * rng.Normal(), 0.25 + 0.1 * (-0.8 * a + 0.6 * b),
                      -0.8 + 0.5 * (0.9 * c + std::sqrt(1 - 0.81) * e)};
    const double vz_std = (s.velocity_mps.z() + 0.8) / 0.5;
    s.restitution = {0.9 + 0.03 * vz_std};
    s.tangential_loss = {0.2};
    if (i % 3 == 0) s.restitution.push_back(0.7), s.tangential_loss.push_back(0.1);
    d.states.push_back(s);
  }
  d.throws = 300;
  d.restitution = {0.85, 0.1, 0.5, 1.0, 400};
  d.tangential_loss = {0.2, 0.05, 0.0, 0.4, 400};
  d.start_x_m = 0.65;
  for (int a = 0; a < 3; ++a) {
    d.start_position_m[a] = {a == 2 ? 1.1 : (a == 0 ? 0.65 : 0.34), 0.03, 0, 0, 300};
    d.start_velocity_mps[a] = {a == 0 ? -2.1 : 0.0, 0.1, 0, 0, 300};
  }
  d.min_bounces = 1;
  d.max_bounces = 3;
  return d;
}

scene::SceneModel Calibrated(bool write_fitted_throws, std::string* text = nullptr) {
  const std::filesystem::path in = testing::SourceDir() / "scenes" / "icub_table.json";
  const scene::SceneModel s = scene::LoadScene(in);
  CalibrationResult r;
  r.constants = ConstantsFromScene(s);
  r.camera_initial = r.camera_fitted = CameraParamsFromScene(s.camera);
  const std::string t =
      CalibratedSceneJson(ReadFile(in), in.string(), r, KnownStates(), "cal", write_fitted_throws);
  if (text != nullptr) *text = t;
  return scene::ParseScene(t, "calibrated.json");
}

struct Draws {
  std::vector<double> y, vy, z, vz, e0, e1;
};
Draws DrawMany(const scene::SceneModel& s, int n) {
  Draws d;
  for (int i = 0; i < n; ++i) {
    Rng rng(DeriveSeed(9, static_cast<uint64_t>(i)));
    const sim::BallThrow b = sim::DrawThrow(s, rng)[0];
    d.y.push_back(b.position_m.y());
    d.vy.push_back(b.velocity_mps.y());
    d.z.push_back(b.position_m.z());
    d.vz.push_back(b.velocity_mps.z());
    d.e0.push_back(b.bounce_restitution[0]);
    d.e1.push_back(b.bounce_restitution[1]);
  }
  return d;
}

TEST(FittedThrows, DrawsKeepTheFittedCorrelationsAndSpread) {
  const scene::SceneModel cal = Calibrated(true);
  ASSERT_TRUE(cal.throw_distribution.has_fitted_throws);
  EXPECT_EQ(cal.throw_distribution.fitted_throws.throws.size(), 300u);
  EXPECT_NEAR(cal.throw_distribution.fitted_throws.kernel_scale, SilvermanKernelScale(6, 300),
              1e-4);
  const Draws d = DrawMany(cal, 4000);
  // the generating law's correlations, means and spreads (sampling error of 300 states ~0.03)
  EXPECT_NEAR(Correlation(d.y, d.vy), -0.8, 0.07);
  EXPECT_NEAR(Correlation(d.z, d.vz), 0.9, 0.05);
  EXPECT_NEAR(Describe(d.y).mean, 0.34, 0.005);
  EXPECT_NEAR(Describe(d.y).stddev, 0.03, 0.003);
  EXPECT_NEAR(Describe(d.vz).stddev, 0.5, 0.05);
  // bounce 0 follows the picked throw: e0 rises with its vz
  EXPECT_GT(Correlation(d.e0, d.vz), 0.6);
  // bounce 1, listed by a third of the throws only (all 0.7): borrowed from those, smoothed
  EXPECT_NEAR(Describe(d.e1).mean, 0.7, 0.005);
  for (double e : d.e1) {
    ASSERT_GE(e, 0.5);
    ASSERT_LE(e, 1.0);
  }
}

TEST(FittedThrows, IndependentRangesLoseTheCorrelations) {
  // the behaviour before fitted_throws (and with --independent-throws): the test above would fail
  const scene::SceneModel cal = Calibrated(false);
  ASSERT_FALSE(cal.throw_distribution.has_fitted_throws);
  const Draws d = DrawMany(cal, 4000);
  EXPECT_NEAR(Correlation(d.y, d.vy), 0.0, 0.05);
  EXPECT_NEAR(Correlation(d.z, d.vz), 0.0, 0.05);
}

TEST(FittedThrows, SameSeedSameThrow) {
  const scene::SceneModel cal = Calibrated(true);
  Rng a(3), b(3), c(4);
  const sim::BallThrow x = sim::DrawThrow(cal, a)[0], y = sim::DrawThrow(cal, b)[0];
  const sim::BallThrow z = sim::DrawThrow(cal, c)[0];
  EXPECT_EQ(x.position_m, y.position_m);
  EXPECT_EQ(x.velocity_mps, y.velocity_mps);
  EXPECT_EQ(x.bounce_restitution, y.bounce_restitution);
  EXPECT_NE(x.velocity_mps, z.velocity_mps);
}

// The scene text with `edit` applied to its JSON, parsed: the error message.
std::string ErrorOf(const std::function<void(nlohmann::ordered_json&)>& edit) {
  std::string text;
  Calibrated(true, &text);
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
  edit(j);
  try {
    scene::ParseScene(j.dump(), "bad.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(FittedThrows, BadFieldsNameTheFileAndPath) {
  auto has = [](const std::string& message, const std::string& part) {
    return message.find(part) != std::string::npos;
  };
  std::string m = ErrorOf([](auto& j) {
    j["throw_distribution"]["fitted_throws"]["throws"][2]["restitution"][0] = 1.5;
  });
  EXPECT_TRUE(has(m, "bad.json: /throw_distribution/fitted_throws/throws/2/restitution/0")) << m;
  EXPECT_TRUE(has(m, "[0, 1]")) << m;
  m = ErrorOf([](auto& j) { j["throw_distribution"]["fitted_throws"]["throws"][0]["spin"] = 1; });
  EXPECT_TRUE(has(m, "/throw_distribution/fitted_throws/throws/0/spin")) << m;
  m = ErrorOf([](auto& j) {
    j["throw_distribution"]["fitted_throws"]["throws"] = nlohmann::ordered_json::array();
  });
  EXPECT_TRUE(has(m, "/throw_distribution/fitted_throws/throws")) << m;
  m = ErrorOf([](auto& j) { j["throw_distribution"]["fitted_throws"]["kernel_scale"] = -1; });
  EXPECT_TRUE(has(m, "/throw_distribution/fitted_throws/kernel_scale")) << m;
  m = ErrorOf([](auto& j) {
    j["throw_distribution"]["fitted_throws"]["throws"][1]["velocity_mps"] = {1, 2};
  });
  EXPECT_TRUE(has(m, "/throw_distribution/fitted_throws/throws/1/velocity_mps")) << m;
  m = ErrorOf([](auto& j) { j["throw_distribution"].erase("bounce_restitution"); });
  EXPECT_TRUE(has(m, "/throw_distribution/fitted_throws/throws/0/restitution")) << m;
  EXPECT_TRUE(has(m, "bounce_restitution")) << m;
}

TEST(FittedThrows, TheCalibratedSceneOfTheRepoHasThem) {
  // scenes/icub_table_calibrated.json, regenerated by the command in docs/calibration.md
  const scene::SceneModel s =
      scene::LoadScene(testing::SourceDir() / "scenes" / "icub_table_calibrated.json");
  ASSERT_TRUE(s.throw_distribution.has_fitted_throws);
  EXPECT_GE(s.throw_distribution.fitted_throws.throws.size(), 30u);
}

}  // namespace
}  // namespace evtraj::calib
