// Online sub-sampling of the tracker output (paper Sec. II): raw (every point), fixed-rate (one
// sample every F ms, as a frame camera) and spatial (one sample every D px of motion, as an event
// camera). Each takes one tracker point at a time, exactly as behind a live camera.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "evtraj/core/track/track.h"

namespace evtraj {

enum class SamplingStrategy { kRaw, kFixedRate, kSpatial };

// "raw", "fixed", "spatial"; parsing throws evtraj::Error listing the accepted names.
std::string StrategyName(SamplingStrategy strategy);
SamplingStrategy ParseStrategyName(const std::string& name);

// Where a spatial sample is placed once the path has moved D px from the last sample.
//  - kFirstPast: at the first tracker point whose distance is >= D (the sample is that tracker
//    point, with its own time). Steps overshoot D by up to one tracker step.
//  - kCrossing: at the point where the polyline of tracker points crosses distance D, position
//    and time linearly interpolated on the segment between the previous and the newest tracker
//    point; steps are exactly D. This is what a tracker that itself emits every D px gives (the
//    recorded trajectories' centre-of-mass tracker, spatial_delta = 2 px).
enum class SpatialMode { kFirstPast, kCrossing };

// "first-past", "crossing"; parsing throws evtraj::Error listing the accepted names.
std::string SpatialModeName(SpatialMode mode);
SpatialMode ParseSpatialModeName(const std::string& name);

struct SamplerOptions {
  SamplingStrategy strategy = SamplingStrategy::kRaw;
  // Fixed-rate period F, µs (default 5000 = 5 ms, 200 Hz).
  int64_t period_us = 5'000;
  // Spatial step D, px (default 2).
  double distance_px = 2;
  // Placement of spatial samples (default kCrossing, JSON/CLI "crossing"; the former behaviour
  // is kFirstPast, "first-past").
  SpatialMode spatial_mode = SpatialMode::kCrossing;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
};

// Online sub-sampling of a tracker's output. Thread-safety: a sampler is mutable state for one
// trajectory; sample trajectories in parallel with one sampler each.
class Sampler {
 public:
  virtual ~Sampler() = default;
  // Feeds the next tracker point (non-decreasing time) and appends the samples it releases to
  // `out`: none or one, except for a fixed-rate sampler after a gap longer than F and a crossing
  // spatial sampler after a tracker step longer than D.
  virtual void Push(const TrackPoint& point, std::vector<TrackPoint>* out) = 0;
  // Forgets all state: the next point starts a new trajectory.
  virtual void Reset() = 0;
};

// Every tracker point is a sample.
class RawSampler final : public Sampler {
 public:
  void Push(const TrackPoint& point, std::vector<TrackPoint>* out) override;
  void Reset() override {}
};

// Samples at the instants t_k = t_0 + k F (t_0 = the first point's time, which is sample 0). The
// sample at t_k is stamped exactly t_k, at the position linearly interpolated between the last
// tracker point at or before t_k and the first one after it; it is released when that later point
// arrives (or at once if a point falls exactly on t_k). So the rate is exactly 1000/F Hz.
class FixedRateSampler final : public Sampler {
 public:
  explicit FixedRateSampler(int64_t period_us);
  void Push(const TrackPoint& point, std::vector<TrackPoint>* out) override;
  void Reset() override { started_ = false; }

 private:
  int64_t period_us_;
  bool started_ = false;
  TrackPoint previous_;
  int64_t next_us_ = 0;
};

// Spatial sampling: the first point is a sample; afterwards a sample is taken each time the path
// has moved D px (Euclidean) from the last sample.
//  - kFirstPast: a tracker point is a sample when its distance from the last sample is at least
//    D px (tolerance 1e-9 px, so exact multiples count). Samples are tracker points, with their
//    own times.
//  - kCrossing: with P the previous tracker point, N the newest and L the last sample, the sample
//    is P + s (N - P) for the s in (0, 1] where |P + s (N - P) - L| = D, stamped
//    round(t_P + s (t_N - t_P)) µs; then L is that sample and the rest of the segment is searched
//    again, so one long tracker step can release several samples. Consecutive samples are exactly
//    D apart (a crossing within 1e-9 px of N is placed at N). Strictly online: a sample is
//    released as soon as the newest tracker point reaches it, nothing after N is looked at.
class SpatialSampler final : public Sampler {
 public:
  explicit SpatialSampler(double distance_px, SpatialMode mode = SpatialMode::kCrossing);
  void Push(const TrackPoint& point, std::vector<TrackPoint>* out) override;
  void Reset() override { started_ = false; }
  SpatialMode mode() const { return mode_; }

 private:
  void PushCrossing(const TrackPoint& point, std::vector<TrackPoint>* out);

  double distance_px_;
  SpatialMode mode_;
  bool started_ = false;
  TrackPoint last_;
  // kCrossing: the previous tracker point, time kept unrounded.
  double previous_u_px_ = 0, previous_v_px_ = 0, previous_t_us_ = 0;
};

// The sampler for options.strategy (options validated first).
std::unique_ptr<Sampler> MakeSampler(const SamplerOptions& options);

// Runs a fresh sampler over a whole track.
Track SampleTrack(const Track& track, const SamplerOptions& options);

}  // namespace evtraj
