// MeasureFidelity against analytic tracks: two parabolic arcs of known image gravity meeting at a
// bounce of known height, sampled every 4 ms — the statistics must not depend on when the track
// starts (tracker output starts late: the centre-of-mass tracker's acquisition).
#include "evtraj/core/track/track_fidelity.h"

#include <gtest/gtest.h>

#include <cmath>

#include "evtraj/core/util/rng.h"

namespace evtraj {
namespace {

// v(t) = line - h + g/2 (t - t_apex)^2 per arc (image y down), bounce at t_b = start + 0.3 s.
Track TwoArcs(int64_t start_us, double g_pxps2, double line_px) {
  Track t;
  const double tb = 0.3;
  for (int64_t us = 0; us <= 600'000; us += 4000) {
    const double s = us * 1e-6;
    // both arcs reach the line at tb: the first falls from its apex at 0, the second rises to
    // its apex at 0.5 s
    const double v = s <= tb ? line_px - 0.5 * g_pxps2 * (tb * tb - s * s)
                             : line_px - 0.5 * g_pxps2 * (0.04 - (s - 0.5) * (s - 0.5));
    t.push_back({start_us + us, 300 - 400 * s, v});
  }
  return t;
}

TEST(TrackFidelity, BounceLineAndArcGravityDoNotDependOnTheStartTime) {
  for (int64_t start_us : {0, 9000, 50'000, 1'000'000}) {
    const TrajectoryFidelity f = MeasureFidelity(TwoArcs(start_us, 2200, 138));
    EXPECT_EQ(f.bounces, 1) << start_us;
    EXPECT_NEAR(f.bounce_line_px, 138, 0.05) << start_us;
    ASSERT_EQ(f.gravity_pxps2.size(), 2u) << start_us;
    // arcs cut at the bounce: pure parabolas, their fitted gravity exact
    for (double g : f.gravity_pxps2) EXPECT_NEAR(g, 2200, 1.0) << start_us;
    ASSERT_EQ(f.apex_ratio.size(), 0u) << start_us;
  }
}

// A complete arc between two bounces whose rising half has image gravity g_rise and horizontal
// speed u_rise and whose falling half has g_fall and u_fall (position continuous at the apex, at
// t = 0.25 s), with a falling lead-in to the first bounce (t = 0) and a rising lead-out from the
// second: the half-arc ratios are the ratios put in, each half a pure parabola and line.
Track ArcWithHalves(double g_rise, double g_fall, double u_rise, double u_fall) {
  Track t;
  const double line = 138, ta = 0.25;
  const double h_rise = 0.5 * g_rise * ta * ta;          // apex height over the line
  const double t_fall = std::sqrt(2 * h_rise / g_fall);  // apex to the second bounce
  const double t1 = ta + t_fall;                         // the second bounce
  const double lead = 0.2, end = t1 + 0.2;
  for (int64_t us = 0; us * 1e-6 <= lead + end; us += 4000) {
    const double s = us * 1e-6 - lead;  // 0 at the first bounce
    double v, u;
    if (s < 0) {  // falling into the first bounce
      v = line + g_rise * ta * s + 0.5 * g_rise * s * s;
      u = 250 - u_rise * s;
    } else if (s < ta) {
      v = line - h_rise + 0.5 * g_rise * (s - ta) * (s - ta);
      u = 250 - u_rise * s;
    } else if (s < t1) {
      v = line - h_rise + 0.5 * g_fall * (s - ta) * (s - ta);
      u = 250 - u_rise * ta - u_fall * (s - ta);
    } else {  // rising out of the second bounce
      const double r = s - t1;
      v = line - g_fall * t_fall * r + 0.5 * g_fall * r * r;
      u = 250 - u_rise * ta - u_fall * (s - ta);
    }
    t.push_back({us, u, v});
  }
  return t;
}

TEST(TrackFidelity, ArcHalvesGiveTheFallingOverRisingGravityAndSpeed) {
  // equal halves: both ratios 1
  TrajectoryFidelity f = MeasureFidelity(ArcWithHalves(2300, 2300, 400, 400));
  EXPECT_EQ(f.bounces, 2);
  ASSERT_EQ(f.fall_rise_gravity.size(), 1u);
  EXPECT_NEAR(f.fall_rise_gravity[0], 1.0, 1e-6);
  ASSERT_EQ(f.fall_rise_u_speed.size(), 1u);
  EXPECT_NEAR(f.fall_rise_u_speed[0], 1.0, 1e-6);
  // a falling half 30 % less curved and 10 % slower across the image (the apex sample, 2 ms
  // from the apex, lies on one half's curve and is fitted with both: 1e-4 off)
  f = MeasureFidelity(ArcWithHalves(2600, 1820, 420, 378));
  ASSERT_EQ(f.fall_rise_gravity.size(), 1u);
  EXPECT_NEAR(f.fall_rise_gravity[0], 0.7, 1e-3);
  EXPECT_NEAR(f.fall_rise_u_speed[0], 0.9, 1e-3);
  // an arc too short for two 60 ms halves once 45 ms are left out at each bounce: none
  TrajectoryFidelityOptions o;
  o.min_half_arc_us = 300'000;
  EXPECT_TRUE(MeasureFidelity(ArcWithHalves(2300, 2300, 400, 400), o).fall_rise_gravity.empty());
}

// A straight flight at 500 px/s along u, a point every 4 ms, with the stamps or the positions
// across the motion noisy: the timing jitter sees the first and not the second.
TEST(TrackFidelity, TimingJitterIsTheStampNoiseAlongTheMotion) {
  auto track = [](double stamp_sigma_us, double across_sigma_px) {
    Rng rng(11);
    Track t;
    for (int i = 0; i < 150; ++i) {
      const int64_t us = 4000LL * i;
      const double stamp = static_cast<double>(us) + stamp_sigma_us * rng.Normal();
      const double across = across_sigma_px * rng.Normal();
      t.push_back({static_cast<int64_t>(std::llround(stamp)), 300 - 500 * us * 1e-6, 100 + across});
    }
    return t;
  };
  EXPECT_LT(MeasureFidelity(track(0, 0)).timing_jitter_px, 0.01);
  // 1 ms of stamp noise at 500 px/s: 0.5 px along the motion, less the 3 of 20 degrees of
  // freedom the quadratic takes (sqrt(17 / 20)), give or take the median's spread over 14 windows
  EXPECT_NEAR(MeasureFidelity(track(1000, 0)).timing_jitter_px, 0.5 * std::sqrt(17.0 / 20), 0.08);
  const TrajectoryFidelity across = MeasureFidelity(track(0, 0.5));
  EXPECT_LT(across.timing_jitter_px, 0.05);
  EXPECT_GT(across.jitter_px, 0.3);  // the index-based jitter sees the across-motion noise
}

}  // namespace
}  // namespace evtraj
