// Training examples for a model that predicts the end point directly (issue 16 (b)): one example
// per sample of every trajectory, as the online query sees it.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "evtraj/core/learn/window.h"
#include "evtraj/core/track/track.h"

namespace evtraj {

// The model input at the newest sample of `recent` ([w_in][3]: x px, y px, dT ms, oldest first),
// written to `out`. `recent` holds the last min(i + 1, w_in + 1) samples of the trajectory up to
// sample i: with w_in + 1 of them the first only supplies the dT of the second; with fewer (the
// start of a trajectory) the input is left-padded with copies of the first sample at dT 0, and the
// first sample's own dT is 0. So the query answers from the first sample on. Needs 1 <=
// recent.size() <= w_in + 1 (assert). No allocation.
void EndPointInput(std::span<const TrackPoint> recent, int w_in, double* out);

// One window per sample i of each track (a WindowSet with w_out = 1): input EndPointInput at i,
// target (x of the last point px, y of the last point px, time left t_last - t_i ms). `ids` gives
// each track's id for WindowSet::trajectory (default: its index); `ends` (default: each track's
// last point) the true end point of each, e.g. the raw track's last point when `tracks` are its
// samples, or where the ground truth leaves the sensor. Original units. Tracks with fewer than
// `min_points` points are skipped.
WindowSet MakeEndPointWindows(const std::vector<Track>& tracks, int w_in,
                              std::span<const int32_t> ids = {}, size_t min_points = 2,
                              std::span<const TrackPoint> ends = {});

}  // namespace evtraj
