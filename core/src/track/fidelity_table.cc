// The fidelity table, moved out of the study driver so `evtraj calibrate --compare-tracks` prints
// the very table a study report shows.
#include "evtraj/core/track/fidelity_table.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track_fidelity.h"
#include "evtraj/core/util/ks_test.h"
#include "evtraj/core/util/quantile.h"

namespace evtraj {

using json = nlohmann::json;

// One statistic per trajectory (or per arc), synthetic vs recorded: quantiles of each and the
// two-sample KS test.
json FidelityRow(const std::string& name, const std::string& unit,
                 const std::vector<double>& synthetic, const std::vector<double>& recorded,
                 const std::string& if_different) {
  auto dist = [](const std::vector<double>& x) {
    std::vector<double> f;
    for (double v : x)
      if (std::isfinite(v)) f.push_back(v);
    std::sort(f.begin(), f.end());
    if (f.empty()) return json{{"n", 0}};
    return json{{"n", f.size()},
                {"median", QuantileSorted(f, 0.5)},
                {"p10", QuantileSorted(f, 0.1)},
                {"p90", QuantileSorted(f, 0.9)}};
  };
  const KsResult ks = KsTwoSample(synthetic, recorded);
  json row = {{"statistic", name},
              {"unit", unit},
              {"synthetic", dist(synthetic)},
              {"recorded", dist(recorded)},
              {"ks_statistic", ks.statistic},
              {"ks_p", ks.p_value}};
  if (ks.n_a > 0 && ks.n_b > 0 && ks.p_value < 0.05) row["missing"] = if_different;
  return row;
}

// The fidelity table: per-trajectory statistics of the synthetic tracker output against the
// recorded trajectories, raw and after spatial sampling at the main run's D in both placements.
json FidelityTableJson(const std::vector<Track>& tracks, const std::vector<Track>& recorded,
                       double d_px) {
  struct Set {
    std::vector<double> duration, bounces, line, gravity, apex, fall_rise, fall_rise_u, jitter,
        timing, raw_rate, raw_spacing, pause;
    std::map<std::string, std::vector<double>> spacing, cv, rate;
  };
  const double d = d_px;
  auto measure = [&](const std::vector<Track>& in) {
    Set s;
    for (const Track& t : in) {
      if (t.size() < 10) continue;
      const TrajectoryFidelity f = MeasureFidelity(t);
      s.duration.push_back(f.duration_s);
      s.bounces.push_back(f.bounces);
      s.line.push_back(f.bounce_line_px);
      s.gravity.insert(s.gravity.end(), f.gravity_pxps2.begin(), f.gravity_pxps2.end());
      s.apex.insert(s.apex.end(), f.apex_ratio.begin(), f.apex_ratio.end());
      s.fall_rise.insert(s.fall_rise.end(), f.fall_rise_gravity.begin(), f.fall_rise_gravity.end());
      s.fall_rise_u.insert(s.fall_rise_u.end(), f.fall_rise_u_speed.begin(),
                           f.fall_rise_u_speed.end());
      s.jitter.push_back(f.jitter_px);
      s.timing.push_back(f.timing_jitter_px);
      s.raw_rate.push_back(f.rate_hz);
      s.raw_spacing.push_back(f.spacing_px);
      int64_t pause_us = 0;
      for (size_t i = 1; i < t.size(); ++i)
        pause_us = std::max(pause_us, t[i].t_us - t[i - 1].t_us);
      s.pause.push_back(pause_us * 1e-3);
      for (SpatialMode mode : {SpatialMode::kCrossing, SpatialMode::kFirstPast}) {
        SamplerOptions o;
        o.strategy = SamplingStrategy::kSpatial;
        o.distance_px = d;
        o.spatial_mode = mode;
        const Track sampled = SampleTrack(t, o);
        if (sampled.size() < 3) continue;
        const TrajectoryFidelity g = MeasureFidelity(sampled);
        const std::string m = SpatialModeName(mode);
        s.spacing[m].push_back(g.spacing_px);
        s.cv[m].push_back(g.spacing_cv);
        s.rate[m].push_back(g.rate_hz);
      }
    }
    return s;
  };
  const Set a = measure(tracks), b = measure(recorded);
  const std::string dd = "D = " + std::to_string(static_cast<int>(d)) + " px";
  json rows = json::array();
  rows.push_back(FidelityRow("duration", "s", a.duration, b.duration,
                             "where throws end: leaving the view, the table edge or a catch"));
  rows.push_back(FidelityRow("bounces seen", "", a.bounces, b.bounces,
                             "bounce count in view: restitution, throw height or view extent"));
  rows.push_back(FidelityRow("bounce line y", "px", a.line, b.line,
                             "table height / camera pose in the image"));
  rows.push_back(FidelityRow("gravity per arc", "px/s^2", a.gravity, b.gravity,
                             "image-plane gravity: depth of the throws and focal length"));
  rows.push_back(FidelityRow("apex ratio", "", a.apex, b.apex,
                             "restitution spread per bounce (spin, ball and table variation)"));
  rows.push_back(FidelityRow(
      "arc gravity, falling / rising half (45 ms from the bounces)", "", a.fall_rise, b.fall_rise,
      "a vertical offset that follows the direction of motion: how the sensor sees the ball's "
      "shaded underside against its background, and its ON/OFF balance (drag only if the "
      "horizontal speed row differs too)"));
  rows.push_back(FidelityRow("horizontal speed, falling / rising half", "", a.fall_rise_u,
                             b.fall_rise_u, "drag, or the throws' motion in depth (perspective)"));
  rows.push_back(FidelityRow("jitter (9-point Savitzky-Golay residual)", "px", a.jitter, b.jitter,
                             "tracker noise: event density and the tracker's queue length"));
  rows.push_back(FidelityRow("timing jitter (along the motion, about u(t), v(t) quadratics)", "px",
                             a.timing, b.timing,
                             "the time stamps: the sensor's or host's clock and readout "
                             "(emulation.clock_jitter)"));
  rows.push_back(FidelityRow("raw rate", "Hz", a.raw_rate, b.raw_rate,
                             "tracker update granularity (events per update, spatial delta)"));
  rows.push_back(FidelityRow("raw spacing", "px", a.raw_spacing, b.raw_spacing,
                             "tracker update granularity (events per update, spatial delta)"));
  rows.push_back(FidelityRow("longest pause", "ms", a.pause, b.pause,
                             "a still ball: held before the throw (throw_distribution.release) or "
                             "stalling at the image edge"));
  for (const char* m : {"crossing", "first-past"}) {
    auto get = [&](const std::map<std::string, std::vector<double>>& x) {
      return x.count(m) ? x.at(m) : std::vector<double>{};
    };
    rows.push_back(FidelityRow("spacing after " + dd + " (" + m + ")", "px", get(a.spacing),
                               get(b.spacing), "the sampler's placement on the tracker output"));
    rows.push_back(FidelityRow("spacing CV after " + dd + " (" + m + ")", "", get(a.cv), get(b.cv),
                               "the sampler's placement on the tracker output"));
    rows.push_back(FidelityRow("rate after " + dd + " (" + m + ")", "Hz", get(a.rate), get(b.rate),
                               "the sampler's placement on the tracker output"));
  }
  return {{"rows", rows},
          {"synthetic_trajectories", tracks.size()},
          {"recorded_trajectories", recorded.size()}};
}

}  // namespace evtraj
