// Per-trajectory statistics that tell whether synthetic trajectories look like recorded ones:
// what the fidelity section of a study report compares, statistic by statistic, with a
// two-sample Kolmogorov–Smirnov test (core/util/ks_test.h).
#pragma once

#include <vector>

#include "evtraj/core/track/track.h"
#include "evtraj/core/track/track_shape.h"

namespace evtraj {

struct TrajectoryFidelityOptions {
  // Bounce detection (track_shape.h).
  TrackShapeOptions shape;
  // An arc (the part between two bounces, or before the first / after the last) is fitted with a
  // parabola v(t) when it spans at least this long (µs, default 80000) and this many points.
  int64_t min_arc_us = 80'000;
  int min_arc_points = 8;
  // Jitter: RMS residual of a centred Savitzky–Golay fit of this window (odd, points) and order.
  int jitter_window = 9;
  int jitter_order = 2;
  // Timing jitter: windows of this many consecutive points (every half window), spanning at most
  // timing_max_span_us and no bounce.
  int timing_window = 20;
  int64_t timing_max_span_us = 120'000;
  // Arc halves: each complete arc's rising and falling half (split at its apex), without the
  // points within half_arc_skip_us of either bounce (the tracker's corner transients), fitted when
  // a half spans at least min_half_arc_us and min_arc_points.
  int64_t half_arc_skip_us = 45'000;
  int64_t min_half_arc_us = 60'000;
};

struct TrajectoryFidelity {
  double duration_s = 0;
  int bounces = 0;
  // Mean image y (px) of the bounces (NaN without one).
  double bounce_line_px = 0;
  // Image-plane gravity of each fitted arc, px/s² (2 x the parabola's t² coefficient; down > 0).
  std::vector<double> gravity_pxps2;
  // Apex height above the bounce line of each complete arc (between two bounces) over that of the
  // arc before it.
  std::vector<double> apex_ratio;
  // Per complete arc: the falling half's image gravity over the rising half's (a parabola v(t)
  // each), and the falling half's mean horizontal image speed |du/dt| over the rising half's (a
  // line u(t) each). Perspective alone puts both below 1 for a throw moving away from the camera;
  // drag lowers both; a vertical bias that follows the direction of motion lowers the first only.
  std::vector<double> fall_rise_gravity;
  std::vector<double> fall_rise_u_speed;
  // RMS Savitzky–Golay residual, px (NaN for too short a track).
  double jitter_px = 0;
  // Along the motion, the RMS scatter of the points about quadratics u(t), v(t) fitted over a
  // window (median over the windows, px; NaN without one): the noise in the tracker's time
  // stamps (and in its position along the motion), which the jitter over the point index above
  // does not see. Across the motion the two agree.
  double timing_jitter_px = 0;
  // Consecutive point spacing: mean (px) and coefficient of variation; mean rate (Hz).
  double spacing_px = 0;
  double spacing_cv = 0;
  double rate_hz = 0;
};

// Throws evtraj::Error on an empty track. Thread-safe (pure).
TrajectoryFidelity MeasureFidelity(const Track& track,
                                   const TrajectoryFidelityOptions& options = {});

}  // namespace evtraj
