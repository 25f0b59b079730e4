// Why a row of the fidelity table fails (issue 13): for each statistic whose KS test says the
// synthetic tracks differ from the recorded ones, measurements that separate the candidate
// causes, computed from the same tracks, and a sentence naming the effect they point at.
//
//  - duration, raw rate: a track's duration is the image width it spans over its horizontal image
//    speed, and its rate is its path speed over its point spacing; which factor differs says
//    whether the throws are slower (speed) or start/end elsewhere (span, dropouts). The recorded
//    throws' speed against their file order shows a drift of the recording session.
//  - bounce line: the line of the lowest tracked points is the true contact line minus the
//    tracker's rounding of the V (its queue mean averages the descent and the ascent); the apex
//    of parabolas fitted on either side of the bounce (the V's corner) is free of it. If the
//    apex lines agree and the rounding differs, the tracker's time window differs (estimated
//    from the rounding and the slopes), not the camera or the table. The track's mean offset
//    from the V just before and after the corner tells a rounding queue mean from one biased
//    along the motion (which stays below the rising arc while the queue refills).
//  - gravity per arc: arcs split by kind (entry arc before the first bounce, complete arcs between
//    two bounces, exit arc after the last), each with its horizontal image acceleration: a
//    tracker hook at the image border shows as a large |u''| in entry/exit arcs only, a drag as
//    a deceleration in complete arcs, perspective/depth as a gravity offset there.
//  - jitter: the Savitzky–Golay residual split into its component along the motion (spacing and
//    time granularity of the tracker's output) and across it (position noise of the queue mean).
//  - arc gravity, falling / rising half: the horizontal row beside it (drag and motion in depth
//    move both), how the two co-vary across the recorded arcs, and whether the recorded ratio
//    drifts with the file order (a property of the recording session, not of the physics).
// Every difference of medians carries a bootstrap interval (seeded: deterministic).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "evtraj/core/track/track.h"

namespace evtraj::study {

struct FidelityDiagnosisOptions {
  // Rows with KS p below this get a diagnosis. Default 0.05.
  double alpha = 0.05;
  // Bootstrap resamples and level of the intervals, and their seed. Defaults 1000, 0.95, 1.
  int resamples = 1000;
  double level = 0.95;
  uint64_t seed = 1;
  // Tracks with fewer points are left out, as in the fidelity table. Default 10.
  int min_points = 10;
  // Sensor size (px) and the margin (px) inside which a ball counts as fully in view: a
  // track's entry and exit are its parts closer to the border. Defaults 304 x 240 (ATIS), 12.
  double width_px = 304, height_px = 240, border_margin_px = 12;

  // Throws evtraj::Error naming the bad field.
  void Validate() const;
};

// One quantity of the evidence: medians of both sets, their difference (synthetic - recorded)
// with its bootstrap interval, and the KS p of the two samples.
struct DiagnosisQuantity {
  double synthetic = 0, recorded = 0;
  double difference = 0, ci_low = 0, ci_high = 0;
  double ks_p = 1;
  size_t n_synthetic = 0, n_recorded = 0;
};

// Per-arc measurements (the arcs of track_fidelity.h's MeasureFidelity).
struct ArcMeasure {
  // "entry" (before the first bounce), "between" (two bounces), "exit" (after the last bounce),
  // "whole" (a track without a bounce).
  const char* kind = "whole";
  // 2x the t^2 coefficient of parabolas fitted to v(t) and u(t), px/s^2.
  double gravity_pxps2 = 0;
  double u_accel_pxps2 = 0;
};

// Per-bounce measurements.
struct BounceMeasure {
  double u_px = 0;
  // Lowest tracked point within ±20 ms (the fidelity table's bounce line).
  double line_px = 0;
  // Corner of the V: where parabolas fitted to v(t) 12..70 ms before and after the bounce
  // meet; NaN when either side is too short.
  double apex_px = 0;
  // apex - line (px) and the boxcar window that rounds a V of these slopes so much, ms.
  double rounding_px = 0;
  double window_ms = 0;
  // Mean of v - the V (the two parabolas, each on its side of the corner) over the points
  // 0..12 ms before and after the corner, px, + = below the V. A queue mean rounds the corner
  // (both < 0); a mean biased towards the ball's leading edge holds the old offset past the
  // corner while the queue refills, so the track stays below the rising arc (after > 0).
  double before_px = 0, after_px = 0;
};

// Per-track measurements that the diagnosis compares.
struct TrackMeasure {
  double duration_s = 0;
  // The duration split at the first and last points at least border_margin_px inside the
  // image: entry, inside and exit times (s; NaN when no point is inside), and the horizontal
  // image speed over the inside part (px/s).
  double entry_s = 0, inside_s = 0, exit_s = 0, inside_u_speed_pxps = 0;
  // Path length over the duration, px/s: of the track on a 10 ms grid (the ball's image speed,
  // insensitive to jitter), and the raw track's path over that one (> 1: jitter lengthens the
  // path, and a tracker that emits every delta px emits more often).
  double path_speed_pxps = 0, path_inflation = 0;
  // Share of the duration in gaps of more than 10 ms between points.
  double gap_share = 0;
  // The longest gap between two points (ms) among the first 15 % of the points (where the
  // recorded hand holds the ball before the throw) and among the rest.
  double entry_pause_ms = 0, later_pause_ms = 0;
  // RMS of the 9-point quadratic Savitzky–Golay residual along and across the motion, px.
  double jitter_along_px = 0, jitter_across_px = 0;
  std::vector<ArcMeasure> arcs;
  std::vector<BounceMeasure> bounces;
  // Per complete arc, its falling half over its rising half: image gravity and horizontal speed
  // (MeasureFidelity's fall_rise_gravity and fall_rise_u_speed; left empty unless both have one
  // value per arc, so the two pair up).
  std::vector<double> fall_rise_gravity, fall_rise_u_speed;
};

// Throws evtraj::Error on an empty track. Thread-safe (pure).
TrackMeasure MeasureForDiagnosis(const Track& track, const FidelityDiagnosisOptions& options = {});

// Medians, their difference with a bootstrap interval (`rng_seed`), and KS p. Non-finite values
// are ignored; empty samples give NaN medians.
DiagnosisQuantity CompareSamples(const std::vector<double>& synthetic,
                                 const std::vector<double>& recorded,
                                 const FidelityDiagnosisOptions& options, uint64_t rng_seed);

// The diagnosis of every row of `table` (FidelityTableJson) whose KS p < alpha and whose
// statistic has a diagnosis: {"<statistic>": {"text": sentence, "evidence": {name: quantity
// json}}}. Deterministic for a seed. Thread-safe (pure).
nlohmann::json DiagnoseFidelity(const std::vector<Track>& synthetic,
                                const std::vector<Track>& recorded, const nlohmann::json& table,
                                const FidelityDiagnosisOptions& options = {});

// DiagnoseFidelity, written into the table: each diagnosed row gets "diagnosis" (the object
// above) and its "missing" becomes the diagnosis' sentence.
void AddFidelityDiagnosis(const std::vector<Track>& synthetic, const std::vector<Track>& recorded,
                          nlohmann::json* table, const FidelityDiagnosisOptions& options = {});

}  // namespace evtraj::study
