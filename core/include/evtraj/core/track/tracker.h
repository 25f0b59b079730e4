// The paper's ROI tracker (Monforte et al. 2020, Sec. II): events inside a square region of
// interest of side R are accumulated, the ROI moves to their mean position and the tracker emits
// <x_b, y_b, t_b> at each update. The first update uses the whole image as ROI, later ones size R.
//
// Also the choice between it and the recorded data's centre-of-mass tracker (com_tracker.h):
// TrackerOptions.kind, one online AnyTracker and one batch entry point TrackEvents().
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "evtraj/core/events/event.h"
#include "evtraj/core/track/com_tracker.h"
#include "evtraj/core/track/track.h"

namespace evtraj {

// Which tracker turns events into a track.
//  - kRoi ("roi"): the paper's ROI tracker below (class Tracker), a point every
//    events_per_update in-ROI events (~0.9 px apart on emulated events of the default scene).
//  - kCenterOfMass ("com"): the recorded trajectories' tracker (CenterOfMassTracker), a point
//    each time the queue mean has moved more than com.delta_px (~2 px apart).
enum class TrackerKind { kRoi, kCenterOfMass };

// "roi", "com"; parsing throws evtraj::Error listing the accepted names.
std::string TrackerKindName(TrackerKind kind);
TrackerKind ParseTrackerKindName(const std::string& name);

// Defaults are tuned on emulated events of the default scene (ATIS 304x240, ball radius 6-10 px,
// ~600 px/s, ~100 events per px of motion, ~60k events/s): a point about every 1 px (~500 Hz),
// mean error ~2.4 px against the projected centre when the ball's shadow is soft. A sparser
// sensor (fewer events per px) wants proportionally smaller events_per_update/window_events/
// min_events; the recorded trajectories' tracker emitted every ~2 px at ~260 Hz.
struct TrackerOptions {
  // The tracker TrackEvents() and AnyTracker run (default kRoi, JSON "kind": "roi" | "com"). The
  // ROI fields below are the kRoi tracker's, `com` the kCenterOfMass tracker's; class Tracker
  // itself is always the ROI tracker and ignores `kind` and `com`.
  TrackerKind kind = TrackerKind::kRoi;
  // Options of the centre-of-mass tracker (JSON "com": {...}, see CenterOfMassOptions).
  CenterOfMassOptions com;

  // Side R of the square ROI, px (default 40): holds a 15 px-radius ball plus the motion between
  // updates. Events with |x - u| <= R/2 and |y - v| <= R/2 are inside.
  double roi_size_px = 40;
  // Update granularity: new in-ROI events between two updates (default 160); every update
  // emits a point. Since a moving ball makes events in proportion to the distance it travels,
  // this sets the spatial step of the raw output (~0.9 px on emulated events of the default
  // scene, ~100 events per px of motion).
  int events_per_update = 160;
  // Capacity of the FIFO of in-ROI events the mean is taken over (default 320). Stale events leave
  // it three ways: pushed out by newer ones, older than max_event_age_us, or outside the ROI after
  // it moved. The mean lags the ball by about speed * (FIFO time span) / 2.
  int window_events = 320;
  // Events older than this (relative to the newest event) no longer count, µs (default 10000).
  int64_t max_event_age_us = 10'000;
  // An update is accepted only if at least this many FIFO events lie inside the ROI (default 80);
  // it also is the density needed to acquire the target on the whole image.
  int min_events = 80;
  // Lost: no accepted update for this long, µs (default 20000). The tracker then clears its state
  // and re-acquires on the whole image, as on the first update.
  int64_t lost_timeout_us = 20'000;

  // Throws evtraj::Error naming the offending field (com.* fields as "CenterOfMassOptions.*").
  void Validate() const;
};

// Every field by its JSON name ({"kind", "roi_size_px", ..., "com": {"queue_events", ...}}), for
// stage cache keys and manifests.
nlohmann::json TrackerOptionsToJson(const TrackerOptions& options);

enum class TrackerState { kAcquiring, kTracking };

// Online tracker: one event at a time, no allocation after construction. Thread-safety: an
// instance is mutable state for one event stream; track streams in parallel with one each.
class Tracker {
 public:
  Tracker(const TrackerOptions& options, int width, int height);

  // Feeds one event (time-ordered); returns the new position when this event completes an update.
  std::optional<TrackPoint> Push(const Event& event);
  // Back to the initial state (acquiring on the whole image).
  void Reset();

  TrackerState state() const { return state_; }
  bool tracking() const { return state_ == TrackerState::kTracking; }
  // Times the target was declared lost since construction/Reset, and times it was (re)acquired.
  int64_t losses() const { return losses_; }
  int64_t acquisitions() const { return acquisitions_; }
  const TrackerOptions& options() const { return options_; }

 private:
  struct Sample {
    int64_t t_us;
    float x, y;
  };
  bool InRoi(double x, double y, double u, double v, double half) const;
  void PushFifo(const Sample& s);
  // Mean of the FIFO events inside the ROI of half-size `half` around (u, v), newer than
  // `oldest_us`; returns the count.
  int MeanInRoi(double u, double v, double half, int64_t oldest_us, double* mean_u,
                double* mean_v) const;
  // Keeps only FIFO events inside the current ROI and not stale (in order).
  void CompactFifo(int64_t oldest_us);
  std::optional<TrackPoint> TryAcquire(int64_t now_us);
  std::optional<TrackPoint> TryUpdate(int64_t now_us);

  TrackerOptions options_;
  int width_;
  int height_;
  TrackerState state_ = TrackerState::kAcquiring;
  // Ring buffer of the last window_events events (whole image when acquiring, in-ROI otherwise).
  std::vector<Sample> fifo_;
  size_t head_ = 0;  // index of the oldest
  size_t count_ = 0;
  int new_events_ = 0;
  double u_ = 0, v_ = 0;
  int64_t last_update_us_ = 0;
  int64_t losses_ = 0;
  int64_t acquisitions_ = 0;
};

// The tracker options.kind selects, behind one online interface (no virtual call: a variant).
class AnyTracker {
 public:
  AnyTracker(const TrackerOptions& options, int width, int height);

  // Feeds one event (time-ordered); returns the point this event makes, if any.
  std::optional<TrackPoint> Push(const Event& event) {
    return std::visit([&](auto& t) { return t.Push(event); }, tracker_);
  }
  void Reset() {
    std::visit([](auto& t) { t.Reset(); }, tracker_);
  }
  bool tracking() const {
    return std::visit([](const auto& t) { return t.tracking(); }, tracker_);
  }
  int64_t losses() const {
    return std::visit([](const auto& t) { return t.losses(); }, tracker_);
  }
  int64_t acquisitions() const {
    return std::visit([](const auto& t) { return t.acquisitions(); }, tracker_);
  }
  TrackerKind kind() const { return kind_; }

 private:
  TrackerKind kind_;
  std::variant<Tracker, CenterOfMassTracker> tracker_;
};

// Summary of tracking a whole packet.
struct TrackResult {
  Track track;
  int64_t events = 0;
  int64_t losses = 0;
  int64_t acquisitions = 0;
};

// Runs a fresh tracker of options.kind over the packet (its sensor size).
TrackResult TrackEvents(const EventPacket& events, const TrackerOptions& options = {});

}  // namespace evtraj
