// The recording system's timestamp error (emulator/include/evtraj/emulator/clock_jitter.h):
// the offsets against the Ornstein-Uhlenbeck process they are drawn from, and in the emulation,
// the same events at other times.
#include "evtraj/emulator/clock_jitter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "evtraj/core/util/error.h"
#include "evtraj/emulator/emulation.h"
#include "test_scene.h"
#include "validate_message.h"

namespace evtraj::emulator {
namespace {

// One event every 100 us for 7.2 s, each at its own pixel, so every event is found again after
// the re-sort.
EventPacket Identifiable() {
  EventPacket p(304, 240);
  for (int i = 0; i < 304 * 240; ++i)
    p.Push({100LL * i, static_cast<uint16_t>(i % 304), static_cast<uint16_t>(i / 304), 1});
  return p;
}

// The offset of event i (its pixel says which) after the jitter.
std::vector<double> Offsets(const EventPacket& jittered) {
  std::vector<double> d(jittered.size());
  for (const Event& e : jittered) {
    const int i = e.y * 304 + e.x;
    d[i] = static_cast<double>(e.t_us - 100LL * i);
  }
  return d;
}

TEST(ClockJitter, OffsetsAreAnOrnsteinUhlenbeckProcessOfTheGivenSpreadAndCorrelation) {
  const ClockJitterOptions o{.sigma_us = 600, .correlation_us = 1000};
  EventPacket p = Identifiable();
  const int64_t end = p.events().back().t_us;
  ApplyClockJitter(o, 7, 0, end, &p);
  ASSERT_EQ(p.size(), 304u * 240u);
  EXPECT_TRUE(std::is_sorted(p.begin(), p.end(),
                             [](const Event& a, const Event& b) { return a.t_us < b.t_us; }));
  EXPECT_GE(p.events().front().t_us, 0);
  EXPECT_LE(p.events().back().t_us, end);
  // away from the clamped ends (20 sigma)
  const std::vector<double> all = Offsets(p);
  const std::vector<double> d(all.begin() + 200, all.end() - 200);
  double mean = 0;
  for (double x : d) mean += x / d.size();
  auto cov = [&](size_t lag) {
    double c = 0;
    for (size_t i = 0; i + lag < d.size(); ++i) c += (d[i] - mean) * (d[i + lag] - mean);
    return c / (d.size() - lag);
  };
  const double var = cov(0);
  // 7.2 s hold 7200 correlation times: the mean to +-3 standard errors (sigma sqrt(2 tau / T)
  // = 10 us), the spread and the correlations to a few per cent
  EXPECT_NEAR(mean, 0, 30);
  EXPECT_NEAR(std::sqrt(var), 600, 0.06 * 600);
  EXPECT_NEAR(cov(10) / var, std::exp(-1.0), 0.05);  // lag 1 ms = tau
  EXPECT_NEAR(cov(30) / var, std::exp(-3.0), 0.05);
  // linear between knots 125 us apart: neighbours 100 us apart are nearly equal
  EXPECT_GT(cov(1) / var, 0.85);
}

TEST(ClockJitter, SameSeedSameEventsOtherSeedOtherTimesAndZeroIsOff) {
  const ClockJitterOptions o{.sigma_us = 300, .correlation_us = 2000};
  EventPacket a = Identifiable(), b = Identifiable(), c = Identifiable(), off = Identifiable();
  const int64_t end = a.events().back().t_us;
  ApplyClockJitter(o, 1, 0, end, &a);
  ApplyClockJitter(o, 1, 0, end, &b);
  ApplyClockJitter(o, 2, 0, end, &c);
  ApplyClockJitter({.sigma_us = 0, .correlation_us = 2000}, 1, 0, end, &off);
  EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end()));
  EXPECT_FALSE(std::equal(a.begin(), a.end(), c.begin(), c.end()));
  const EventPacket plain = Identifiable();
  EXPECT_TRUE(std::equal(off.begin(), off.end(), plain.begin(), plain.end()));
}

TEST(ClockJitter, OutOfRangeOptionsAreErrorsNamingTheField) {
  auto message = [](const ClockJitterOptions& o) { return testing::ValidateMessage(o); };
  EXPECT_NE(message({.sigma_us = -1}).find("sigma_us"), std::string::npos);
  EXPECT_NE(message({.sigma_us = NAN}).find("sigma_us"), std::string::npos);
  EXPECT_NE(message({.sigma_us = 10, .correlation_us = 0}).find("correlation_us"),
            std::string::npos);
  EXPECT_EQ(message({.sigma_us = 10, .correlation_us = 5}), "");
  EmulationOptions e;
  e.clock_jitter.sigma_us = -3;
  EXPECT_THROW(e.Validate(), Error);
}

// In the emulation the jitter moves the pixel model's events in time and nothing else: the same
// (x, y, polarity) events, each at most a few sigma from its time without it.
TEST(ClockJitter, EmulationKeepsTheEventsAndOnlyMovesTheirTimes) {
  auto s = testing::TableScene();
  const scene::GroundTruth truth = testing::StraightFlight(s, 200'000);
  EmulationOptions o;
  o.renderer = RendererKind::kAnalytic;
  o.pixel = CleanPixelOptions();
  const EmulatedTrajectory plain = EmulateTrajectory(s, truth, o);
  o.clock_jitter = {.sigma_us = 500, .correlation_us = 1000};
  const EmulatedTrajectory moved = EmulateTrajectory(s, truth, o);
  ASSERT_GT(plain.events.size(), 1000u);
  ASSERT_EQ(moved.events.size(), plain.events.size());
  // per pixel and polarity, the k-th event without the jitter is the k-th with it (the offset
  // moves a pixel's events by nearly the same amount, far less than the time between them)
  std::map<std::tuple<int, int, int>, std::vector<int64_t>> a, b;
  for (const Event& e : plain.events) a[{e.x, e.y, e.polarity}].push_back(e.t_us);
  for (const Event& e : moved.events) b[{e.x, e.y, e.polarity}].push_back(e.t_us);
  ASSERT_EQ(a.size(), b.size());
  double moved_sum = 0;
  size_t n = 0, differ = 0;
  for (const auto& [key, times] : a) {
    ASSERT_EQ(b[key].size(), times.size());
    for (size_t k = 0; k < times.size(); ++k) {
      const int64_t d = b[key][k] - times[k];
      EXPECT_LE(std::llabs(d), 5 * 500);
      moved_sum += std::abs(static_cast<double>(d));
      differ += d != 0;
      ++n;
    }
  }
  EXPECT_GT(differ, n * 9 / 10);
  EXPECT_NEAR(moved_sum / n, 400, 120);  // mean |offset| of a normal of sd 500 us: 400 us
}

}  // namespace
}  // namespace evtraj::emulator
