#include "evtraj/study/fidelity_diagnosis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../shared_data.h"
#include "evtraj/core/track/fidelity_table.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track_fidelity.h"
#include "evtraj/core/track/track_stats.h"
#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"

namespace evtraj::study {
namespace {

using json = nlohmann::json;

// An image-plane throw with known causes: u moves left at speed_pxps (plus u_accel_pxps2, e.g. a
// drag), v falls with image gravity g_pxps2 and bounces on line_px with restitution e; an entry
// hook adds hook_u_px, hook_v_px times exp(-t / 20 ms) to u, v; the tracker's window averages the
// ball, moved lead_px along its direction of motion (a mean biased towards the leading edge),
// over the trailing window_ms; noise across and along the motion. Sampled every 4 ms while u
// >= 0 (3 s at most).
struct ImageThrow {
  double u0_px = 300, speed_pxps = 380, u_accel_pxps2 = 0;
  double v0_px = 60, vv0_pxps = 50, g_pxps2 = 2300, line_px = 138, e = 0.85;
  double hook_u_px = 0, hook_v_px = 0, window_ms = 0, noise_across_px = 0, noise_along_px = 0;
  double lead_px = 0;
};

// The noiseless ball at t (s).
void Ball(const ImageThrow& p, double t, double* u, double* v) {
  *u = p.u0_px - p.speed_pxps * t + 0.5 * p.u_accel_pxps2 * t * t +
       p.hook_u_px * std::exp(-t / 0.02);
  double z = p.v0_px, w = p.vv0_pxps, s = t;  // v grows downwards
  for (int k = 0; k < 10; ++k) {
    // time to reach the line: z + w tau + g tau^2 / 2 = line
    const double tau = (-w + std::sqrt(w * w + 2 * p.g_pxps2 * (p.line_px - z))) / p.g_pxps2;
    if (s < tau) break;
    s -= tau;
    w = -p.e * (w + p.g_pxps2 * tau);
    z = p.line_px;
  }
  *v = z + w * s + 0.5 * p.g_pxps2 * s * s + p.hook_v_px * std::exp(-t / 0.02);
}

Track MakeTrack(const ImageThrow& p, Rng& rng) {
  Track out;
  for (double t = 0; t < 3; t += 0.004) {
    double u = 0, v = 0;
    constexpr int kSub = 24;
    for (int k = 0; k < kSub; ++k) {
      const double tk = t - p.window_ms * 1e-3 * (k + 0.5) / kSub;
      double uk, vk, un, vn;
      Ball(p, tk, &uk, &vk);
      Ball(p, tk + 1e-5, &un, &vn);
      const double step = std::hypot(un - uk, vn - vk);
      u += (uk + p.lead_px * (un - uk) / step) / kSub;
      v += (vk + p.lead_px * (vn - vk) / step) / kSub;
    }
    if (u < 0) break;
    // direction of motion from the noiseless ball
    double u1, v1;
    Ball(p, t + 1e-4, &u1, &v1);
    double du = u1 - u, dv = v1 - v;
    const double n = std::hypot(du, dv);
    du /= n, dv /= n;
    const double a = p.noise_along_px * rng.Normal(), c = p.noise_across_px * rng.Normal();
    out.push_back({std::llround(t * 1e6), u + a * du + c * dv, v + a * dv - c * du});
  }
  return out;
}

// `n` throws varying around `base` (start height, speed, restitution), small noise.
std::vector<Track> MakeSet(ImageThrow base, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Track> out;
  for (int i = 0; i < n; ++i) {
    ImageThrow p = base;
    p.v0_px += rng.Uniform(-10, 10);
    p.vv0_pxps += rng.Uniform(-20, 20);
    p.speed_pxps *= rng.Uniform(0.95, 1.05);
    p.e += rng.Uniform(-0.03, 0.03);
    if (p.noise_across_px == 0) p.noise_across_px = 0.05;
    out.push_back(MakeTrack(p, rng));
  }
  return out;
}

const json& Row(const json& table, const std::string& statistic) {
  for (const json& r : table["rows"])
    if (r["statistic"] == statistic) return r;
  ADD_FAILURE() << "no row " << statistic;
  static const json none;
  return none;
}

// The diagnosis of `statistic` for synthetic vs recorded, asserting that its row fails.
json Diagnose(const std::vector<Track>& synthetic, const std::vector<Track>& recorded,
              const std::string& statistic) {
  json table = FidelityTableJson(synthetic, recorded, 2);
  EXPECT_LT(Row(table, statistic)["ks_p"].get<double>(), 0.05) << statistic;
  AddFidelityDiagnosis(synthetic, recorded, &table);
  const json& row = Row(table, statistic);
  EXPECT_TRUE(row.contains("diagnosis")) << statistic;
  EXPECT_EQ(row["missing"], row["diagnosis"]["text"]);
  return row.contains("diagnosis") ? row["diagnosis"] : json::object();
}

// The diagnosis cuts arcs and bounces as MeasureFidelity does and splits the same jitter.
void ExpectSameAsMeasureFidelity(const Track& t) {
  const TrackMeasure m = MeasureForDiagnosis(t);
  const TrajectoryFidelity f = MeasureFidelity(t);
  ASSERT_EQ(m.arcs.size(), f.gravity_pxps2.size());
  for (size_t i = 0; i < m.arcs.size(); ++i)
    EXPECT_NEAR(m.arcs[i].gravity_pxps2, f.gravity_pxps2[i], 1e-6 * std::abs(f.gravity_pxps2[i]));
  ASSERT_EQ(static_cast<int>(m.bounces.size()), f.bounces);
  if (f.bounces > 0) {
    double line = 0;
    for (const BounceMeasure& b : m.bounces) line += b.line_px;
    EXPECT_NEAR(line / f.bounces, f.bounce_line_px, 1e-9);
  }
  const double total = std::hypot(m.jitter_along_px, m.jitter_across_px);
  EXPECT_NEAR(total, ComputeJitterStats({t}).rms_px, 1e-9);
}

TEST(FidelityDiagnosis, MeasuresAsTheFidelityTable) {
  for (const Track& t : MakeSet({}, 5, 1)) ExpectSameAsMeasureFidelity(t);
  EVTRAJ_REQUIRE_SHARED("recorded/trajectories");
  for (const Track& t : ReadRecordedTrajectories(testing::SharedDir() / "recorded/trajectories"))
    if (t.size() >= 10) ExpectSameAsMeasureFidelity(t);
}

// A tracker window of W ms lowers a V of slopes a, b by W ab / 2(a + b): the diagnosis
// recovers W from the tracks, and finds the corners where they are.
TEST(FidelityDiagnosis, BounceLineRoundingRecoversTheTrackerWindow) {
  ImageThrow rounded;
  rounded.window_ms = 10;
  const std::vector<Track> synthetic = MakeSet(rounded, 40, 2), recorded = MakeSet({}, 40, 3);
  const json d = Diagnose(synthetic, recorded, "bounce line y");
  const json& e = d["evidence"];
  EXPECT_NEAR(e["rounding_window"]["synthetic_median"].get<double>(), 10.0, 2.0);
  // unrounded, the lowest sample misses the corner by a fraction of a 4 ms step only
  EXPECT_LT(std::abs(e["rounding"]["recorded_median"].get<double>()), 0.7);
  EXPECT_GT(e["rounding"]["ci_low"].get<double>(), 0.5);
  // the corner is not moved by the window
  EXPECT_LT(std::abs(e["apex_line"]["difference"].get<double>()), 0.2);
  EXPECT_NE(d["text"].get<std::string>().find("the rounding is the larger part"), std::string::npos)
      << d["text"];
  // and a table moved in the image moves the corner instead
  ImageThrow lower;
  lower.line_px = 140;
  const json d2 = Diagnose(MakeSet(lower, 40, 2), recorded, "bounce line y");
  EXPECT_NEAR(d2["evidence"]["apex_line"]["difference"].get<double>(), 2.0, 0.3);
  EXPECT_NE(d2["text"].get<std::string>().find("the corner is the larger part"), std::string::npos)
      << d2["text"];
}

// Off the V about the corner: a plain window rounds it (above the V on both sides), a window
// over a mean led along the motion keeps the descent's downward lead past the corner (below the
// rising arc until the window has refilled), and the diagnosis tells the two apart.
TEST(FidelityDiagnosis, BounceOffsetFromTheVTellsALeadingMeanFromRounding) {
  ImageThrow rounded, led;
  rounded.window_ms = led.window_ms = 10;
  led.lead_px = 1.5;
  const std::vector<Track> synthetic = MakeSet(rounded, 40, 2), recorded = MakeSet(led, 40, 3);
  const json d = Diagnose(synthetic, recorded, "bounce line y");
  const json& e = d["evidence"];
  EXPECT_LT(e["off_v_before"]["synthetic_median"].get<double>(), 0);
  EXPECT_LT(e["off_v_after"]["synthetic_median"].get<double>(), 0);
  EXPECT_GT(e["off_v_after"]["recorded_median"].get<double>(), 0);
  EXPECT_LT(e["off_v_after"]["ci_high"].get<double>(), 0);
  EXPECT_NE(d["text"].get<std::string>().find("off the V"), std::string::npos) << d["text"];
  // an exact V sampled every 4 ms is on it
  for (const Track& t : MakeSet({}, 10, 4))
    for (const BounceMeasure& b : MeasureForDiagnosis(t).bounces) {
      EXPECT_LT(std::abs(b.before_px), 0.1);
      EXPECT_LT(std::abs(b.after_px), 0.1);
    }
}

TEST(FidelityDiagnosis, DurationNamesTheSlowerThrows) {
  ImageThrow slow;
  slow.speed_pxps = 340;
  const std::vector<Track> synthetic = MakeSet({}, 40, 4), recorded = MakeSet(slow, 40, 5);
  const json d = Diagnose(synthetic, recorded, "duration");
  EXPECT_NE(d["text"].get<std::string>().find("the largest part is the inside"), std::string::npos)
      << d["text"];
  const json& speed = d["evidence"]["inside_u_speed"];
  EXPECT_NEAR(speed["difference"].get<double>(), 40, 10);
  EXPECT_LT(speed["ci_low"].get<double>(), 40);
  EXPECT_GT(speed["ci_high"].get<double>(), 40);
  // emitted every 2 px as the tracker does, the rate follows the speed, not the jitter
  SamplerOptions every_2px;
  every_2px.strategy = SamplingStrategy::kSpatial;
  every_2px.distance_px = 2;
  auto emit = [&](const std::vector<Track>& in) {
    std::vector<Track> out;
    for (const Track& t : in) out.push_back(SampleTrack(t, every_2px));
    return out;
  };
  const json r = Diagnose(emit(synthetic), emit(recorded), "raw rate");
  EXPECT_NE(r["text"].get<std::string>().find("is the ball's image speed"), std::string::npos)
      << r["text"];
  EXPECT_NEAR(r["evidence"]["path_speed"]["difference"].get<double>() /
                  r["evidence"]["path_speed"]["recorded_median"].get<double>(),
              40.0 / 340, 0.04);
}

TEST(FidelityDiagnosis, JitterNamesItsComponent) {
  ImageThrow across, along, quiet;
  across.noise_across_px = 0.3;
  along.noise_along_px = 0.4;
  quiet.noise_across_px = 0.2;
  const std::vector<Track> recorded = MakeSet(quiet, 40, 7);
  const json a =
      Diagnose(MakeSet(across, 40, 6), recorded, "jitter (9-point Savitzky-Golay residual)");
  EXPECT_NE(a["text"].get<std::string>().find("is across the motion"), std::string::npos)
      << a["text"];
  const json b =
      Diagnose(MakeSet(along, 40, 6), recorded, "jitter (9-point Savitzky-Golay residual)");
  EXPECT_NE(b["text"].get<std::string>().find("is along the motion"), std::string::npos)
      << b["text"];
}

TEST(FidelityDiagnosis, GravityTellsAnEntryHookFromDrag) {
  const std::vector<Track> synthetic = MakeSet({}, 40, 8);
  ImageThrow hooked;
  // the mean of the visible part of an entering ball is biased inwards, then catches up
  hooked.hook_u_px = -15;
  hooked.hook_v_px = 8;
  const json h = Diagnose(synthetic, MakeSet(hooked, 40, 9), "gravity per arc");
  const std::string ht = h["text"].get<std::string>();
  EXPECT_NE(ht.find("entry arcs"), std::string::npos) << ht;
  EXPECT_NE(ht.find("no sign of drag"), std::string::npos) << ht;
  EXPECT_GT(h["evidence"]["between_u_accel"]["ks_p"].get<double>(), 0.05);
  ImageThrow dragged;
  dragged.u_accel_pxps2 = 150;  // decelerating leftwards motion
  dragged.g_pxps2 = 2200;
  const json g = Diagnose(synthetic, MakeSet(dragged, 40, 9), "gravity per arc");
  const std::string gt = g["text"].get<std::string>();
  EXPECT_NE(gt.find("differs: drag or spin"), std::string::npos) << gt;
  EXPECT_NEAR(-g["evidence"]["between_u_accel"]["difference"].get<double>(), 150, 40);
  EXPECT_EQ(gt.find("entry arcs"), std::string::npos) << gt;
}

TEST(FidelityDiagnosis, ArcHalvesWeighTheHorizontalRowAndFindADriftOverTheFileOrder) {
  // recorded throws whose mean leads the ball along its motion by more and more (2 to 12 px over
  // the file order): the falling half flattens, the horizontal speed's ratio less
  const std::vector<Track> synthetic = MakeSet({}, 40, 12);
  auto leading = [](double u_accel_pxps2) {
    Rng rng(13);
    std::vector<Track> out;
    for (int i = 0; i < 40; ++i) {
      ImageThrow p;
      p.v0_px += rng.Uniform(-10, 10);
      p.speed_pxps *= rng.Uniform(0.95, 1.05);
      p.lead_px = 2 + 0.25 * i;
      p.u_accel_pxps2 = u_accel_pxps2;
      p.noise_across_px = 0.05;
      out.push_back(MakeTrack(p, rng));
    }
    return out;
  };
  const std::string row = "arc gravity, falling / rising half (45 ms from the bounces)";
  const json d = Diagnose(synthetic, leading(0), row);
  const std::string t = d["text"].get<std::string>();
  const json& e = d["evidence"];
  EXPECT_NE(t.find("drifts with the file order"), std::string::npos) << t;
  EXPECT_LT(e["recorded_drift_per_throw"]["ci_high"].get<double>(), 0);  // flatter later
  EXPECT_GT(e["falling_rising_gravity"]["difference"].get<double>(), 0.05);
  EXPECT_GT(e["recorded_covariation"]["rho"].get<double>(), 0.5);
  const double proportion = e["vertical_over_horizontal_difference"].get<double>();
  EXPECT_NEAR(proportion,
              e["falling_rising_gravity"]["difference"].get<double>() /
                  e["falling_rising_horizontal_speed"]["difference"].get<double>(),
              1e-9);
  EXPECT_GT(proportion, 1);  // the lead bends the vertical most
  // a horizontal deceleration on top (drag's horizontal half) lowers the proportion
  const json g = Diagnose(synthetic, leading(300), row);
  EXPECT_LT(g["evidence"]["vertical_over_horizontal_difference"].get<double>(), proportion);
}

TEST(FidelityDiagnosis, DeterministicAndValidated) {
  ImageThrow slow;
  slow.speed_pxps = 340;
  const std::vector<Track> a = MakeSet({}, 20, 10), b = MakeSet(slow, 20, 11);
  const json table = FidelityTableJson(a, b, 2);
  EXPECT_EQ(DiagnoseFidelity(a, b, table).dump(), DiagnoseFidelity(a, b, table).dump());
  FidelityDiagnosisOptions o;
  o.resamples = 0;
  EXPECT_THROW(DiagnoseFidelity(a, b, table, o), Error);
  EXPECT_THROW(MeasureForDiagnosis({}), Error);
}

}  // namespace
}  // namespace evtraj::study
