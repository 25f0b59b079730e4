// Per-trajectory contrast thresholds (emulator/include/evtraj/emulator/threshold_spread.h): the
// draws against the log-normal they come from, and in the emulation, the events of a sensor set to
// the drawn thresholds.
#include "evtraj/emulator/threshold_spread.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"
#include "evtraj/emulator/emulation.h"
#include "test_scene.h"
#include "validate_message.h"

namespace evtraj::emulator {
namespace {

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double Sd(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

TEST(ThresholdSpread, OffLeavesTheNominalThresholds) {
  PixelModelOptions nominal;
  nominal.on_threshold = 0.17;
  nominal.off_threshold = 0.23;
  const PixelModelOptions out = DrawThresholds({}, nominal, 99);
  EXPECT_EQ(out.on_threshold, 0.17);
  EXPECT_EQ(out.off_threshold, 0.23);
}

// Over many trajectories, log(ON · OFF) / 2 spreads by log_sigma around the nominal and
// log(ON / OFF) by polarity_log_sigma around the nominal imbalance, independently; the same seed
// draws the same thresholds.
TEST(ThresholdSpread, DrawsFollowTheirLogNormals) {
  PixelModelOptions nominal;
  nominal.on_threshold = 0.2;
  nominal.off_threshold = 0.3;
  const ThresholdSpreadOptions spread{.log_sigma = 0.3, .polarity_log_sigma = 0.5};
  std::vector<double> common, imbalance;
  for (uint64_t i = 0; i < 20000; ++i) {
    const PixelModelOptions d = DrawThresholds(spread, nominal, DeriveSeed(7, i));
    common.push_back((std::log(d.on_threshold / 0.2) + std::log(d.off_threshold / 0.3)) / 2);
    imbalance.push_back(std::log(d.on_threshold / d.off_threshold) - std::log(0.2 / 0.3));
    EXPECT_EQ(d.threshold_sigma, nominal.threshold_sigma);
  }
  // standard errors: sd / sqrt(20000) = 0.7 % of the sd for the mean, 0.5 % for the sd
  EXPECT_NEAR(Mean(common), 0, 0.01);
  EXPECT_NEAR(Sd(common), 0.3, 0.01);
  EXPECT_NEAR(Mean(imbalance), 0, 0.015);
  EXPECT_NEAR(Sd(imbalance), 0.5, 0.015);
  double cov = 0;
  for (size_t i = 0; i < common.size(); ++i) cov += common[i] * imbalance[i];
  EXPECT_NEAR(cov / static_cast<double>(common.size()) / (0.3 * 0.5), 0, 0.03);
  const PixelModelOptions a = DrawThresholds(spread, nominal, 5);
  const PixelModelOptions b = DrawThresholds(spread, nominal, 5);
  const PixelModelOptions c = DrawThresholds(spread, nominal, 6);
  EXPECT_EQ(a.on_threshold, b.on_threshold);
  EXPECT_EQ(a.off_threshold, b.off_threshold);
  EXPECT_NE(a.on_threshold, c.on_threshold);
}

TEST(ThresholdSpread, OutOfRangeValuesNameTheirField) {
  auto message = [](const ThresholdSpreadOptions& o) { return testing::ValidateMessage(o); };
  EXPECT_NE(message({.log_sigma = -0.1}).find("log_sigma"), std::string::npos);
  EXPECT_NE(message({.log_sigma = NAN}).find("log_sigma"), std::string::npos);
  EXPECT_NE(message({.polarity_log_sigma = 3}).find("polarity_log_sigma"), std::string::npos);
  EXPECT_EQ(message({.log_sigma = 0.3, .polarity_log_sigma = 0.4}), "");
  EmulationOptions e;
  e.threshold_spread.log_sigma = -1;
  EXPECT_THROW(e.Validate(), Error);
}

// A trajectory emulated with a spread is the trajectory emulated by a sensor whose nominal
// thresholds are the ones it reports drawn: the draw reaches the pixel model and nothing else
// changes. Different noise seeds draw different sensors.
TEST(ThresholdSpread, EmulationUsesTheDrawnThresholds) {
  auto s = testing::TableScene();
  const scene::GroundTruth truth = testing::StraightFlight(s, 200'000);
  EmulationOptions o;
  o.renderer = RendererKind::kAnalytic;
  o.pixel = CleanPixelOptions();
  o.pixel.seed = 11;
  const EmulatedTrajectory plain = EmulateTrajectory(s, truth, o);
  EXPECT_EQ(plain.on_threshold, o.pixel.on_threshold);
  o.threshold_spread = {.log_sigma = 0.4, .polarity_log_sigma = 0.4};
  const EmulatedTrajectory spread = EmulateTrajectory(s, truth, o);
  ASSERT_NE(spread.on_threshold, plain.on_threshold);
  ASSERT_NE(spread.off_threshold, plain.off_threshold);
  EmulationOptions fixed = o;
  fixed.threshold_spread = {};
  fixed.pixel.on_threshold = spread.on_threshold;
  fixed.pixel.off_threshold = spread.off_threshold;
  const EmulatedTrajectory same = EmulateTrajectory(s, truth, fixed);
  ASSERT_GT(same.events.size(), 100u);
  ASSERT_EQ(same.events.size(), spread.events.size());
  EXPECT_NE(same.events.size(), plain.events.size());
  for (size_t i = 0; i < same.events.size(); ++i) {
    ASSERT_EQ(same.events[i].t_us, spread.events[i].t_us) << i;
    ASSERT_EQ(same.events[i].x, spread.events[i].x) << i;
    ASSERT_EQ(same.events[i].polarity, spread.events[i].polarity) << i;
  }
  o.pixel.seed = 12;
  EXPECT_NE(EmulateTrajectory(s, truth, o).on_threshold, spread.on_threshold);
}

}  // namespace
}  // namespace evtraj::emulator
