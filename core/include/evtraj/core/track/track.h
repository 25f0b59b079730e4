// A 2-D image-plane trajectory (ground-truth projection or tracker output) and its CSV file.
//
// Trajectory file format (written by `simulate`, `emulate` and `track`; see docs/formats.md):
// a plain CSV file with one header line, comma-separated, '.' decimal point, no comments — so
// numpy.genfromtxt(names=True, delimiter=',') and pandas.read_csv read it as is. Required
// columns: t_us (int64 microseconds), u_px, v_px (image coordinates: u to the right, v down,
// pixel centres at integers). Optional columns are carried through by name (ball, in_view, ...).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace evtraj {

struct TrackPoint {
  int64_t t_us = 0;
  double u_px = 0;
  double v_px = 0;
};

using Track = std::vector<TrackPoint>;

// The point between `a` and `b` at t_us, linear in time: w = (t_us - a.t_us) / (b.t_us - a.t_us)
// (0 when both times are equal), u = a.u + w (b.u - a.u), likewise v. No clamping: a t_us outside
// [a.t_us, b.t_us] extrapolates. For streaming code that holds just the bracketing pair.
TrackPoint InterpolateBetween(const TrackPoint& a, const TrackPoint& b, int64_t t_us);

// The position of `track` at t_us: linear in time (InterpolateBetween) between the last point
// before t_us and the first at or after it. At a time that some point has, that point exactly (the
// first of them if several share it). Outside [front().t_us, back().t_us], or for an empty track,
// std::nullopt: no extrapolation and no clamping, the caller decides. Needs non-decreasing times
// (as ReadTrack guarantees); O(log n).
std::optional<TrackPoint> InterpolateTrack(const Track& track, int64_t t_us);

// `track` cut wherever consecutive points are more than max_gap_us apart: the tracker lost the
// target (left the image, occluded), nothing was observed in between, so a sampler must not
// interpolate across and a window must not span it. The stretches in order, each non-empty;
// max_gap_us <= 0 gives the whole track as one stretch (an empty track gives none).
std::vector<Track> SplitAtGaps(const Track& track, int64_t max_gap_us);

// The stretches back in one track, in order.
Track JoinStretches(const std::vector<Track>& stretches);

// A CSV table of numbers with named columns (all values parsed as double; int64 microseconds up
// to 2^53 are exact).
struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  // Index of a column; throws evtraj::Error naming `source` if absent.
  size_t Column(const std::string& name, const std::string& source = "table") const;
  bool HasColumn(const std::string& name) const;
};

// Parses CSV text (header + numeric rows). Errors name `source`, the line and the column.
CsvTable ParseCsv(const std::string& text, const std::string& source);
CsvTable ReadCsv(const std::filesystem::path& path);

// Reads the t_us,u_px,v_px columns of a trajectory file; when a `ball` column exists only the
// rows of ball `ball` are kept; when an `in_view` column exists, out-of-view rows are dropped if
// `in_view_only`. Timestamps must be non-decreasing.
Track ReadTrack(const std::filesystem::path& path, int ball = 0, bool in_view_only = false);

// Writes t_us,u_px,v_px atomically.
void WriteTrack(const std::filesystem::path& path, const Track& track);

}  // namespace evtraj
