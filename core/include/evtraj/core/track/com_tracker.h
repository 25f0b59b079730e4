// The centre-of-mass tracker that made the recorded trajectories (../shared/recorded/
// trajectories/): event-driven-robotics/end-point-prediction, COMtracker/COMtracker.cpp (YARP
// module, run with `--events 300 --activation_thresh 70 --spatial_delta 2 --update_rate 1
// --reset_time 1.0 --roi_width 80` by its Track_and_Predict.xml, the same as its built-in
// defaults). Our own implementation of what that code does:
//  - a queue holds the newest `queue_events` events that fell inside the ROI when they arrived
//    (the ROI is the whole sensor while acquiring, a square of side roi_size_px around the last
//    mean while tracking; events already queued are never re-filtered when the ROI moves);
//  - acquiring: once `queue_events` fresh events are queued, their mean and RMS radius
//    sigma = sqrt(mean |e - mean|^2) are computed; if k sigma < roi_size_px / 2, with
//    k = sqrt(2) erfinv(activation_fraction), the tracker starts tracking there, else the queue
//    is emptied and the next `queue_events` events are tried;
//  - tracking: after every `events_per_update` new in-ROI events the mean of the whole queue is
//    the new position and the ROI is centred on it; the position is emitted only when it is more
//    than delta_px (strictly) from the last emitted one (the first one after an acquisition is
//    always emitted), stamped with the time of the newest event in the queue;
//  - reset: no emitted point for more than reset_time_us (the source measures wall-clock time
//    in its 100 Hz module loop; we measure event time at each event) -> back to acquiring.
// Where ours differs on purpose: the source truncates the ROI bounds to int (x - 40 -> int); we
// keep them real. The source's sensor size is hard-coded 304x240; ours is the packet's.
//
// Lag: the queue mean is the position at the mean time of the queued events, about
// speed * queue_events / (2 * in-ROI event rate) behind the ball; with emulated events of the
// default scene (~100 events per px of motion) 300 events are ~3 px of motion, so ~1.5 px.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "evtraj/core/events/event.h"
#include "evtraj/core/track/track.h"

namespace evtraj {

// Which event's time an emitted point carries.
//  - kNewestEvent ("newest"): the event that completed the update, the newest in the queue. This
//    is what the source does: it stamps qROI.q.front(), and its queue push_front()s new events
//    and trims from the back, so the front is the newest.
//  - kOldestEvent ("oldest"): the oldest event in the queue (for experiments).
enum class ComStamp { kNewestEvent, kOldestEvent };

// "newest", "oldest"; parsing throws evtraj::Error listing the accepted names.
std::string ComStampName(ComStamp stamp);
ComStamp ParseComStampName(const std::string& name);

struct CenterOfMassOptions {
  // Size of the queue of in-ROI events the mean is taken over (default 300; source `--events`,
  // n_mass, default 300 and 300 in Track_and_Predict.xml). Also the number of events gathered
  // for an acquisition attempt. JSON "queue_events".
  int queue_events = 300;
  // Update granularity: new in-ROI events between two recomputations of the mean (default 1,
  // every event; source `--update_rate`, n_rate, default 1 and 1 in Track_and_Predict.xml). JSON
  // "events_per_update".
  int events_per_update = 1;
  // Side of the square ROI, px (default 80, half-width 40; source `--roi_width`, default 80 and
  // 80 in Track_and_Predict.xml). An event with |x - u| <= side/2 and |y - v| <= side/2 is inside.
  // JSON "roi_size_px".
  double roi_size_px = 80;
  // A point is emitted when the mean is more than this from the last emitted point, px (default
  // 2; source `--spatial_delta`, an int, default 2 and 2 in Track_and_Predict.xml). This is what
  // makes the recorded trajectories ~2 px apart. JSON "delta_px".
  double delta_px = 2;
  // Acquisition test: the fraction of a Gaussian blob's events that should lie within
  // roi_size_px / 2 of its mean (default 0.7; source `--activation_thresh` 70 (%), default 70 and
  // 70 in Track_and_Predict.xml). It sets k = sqrt(2) erfinv(fraction) = 1.036 for 0.7; the queue
  // is accepted when k * RMS radius < roi_size_px / 2. In (0, 1). JSON "activation_fraction".
  double activation_fraction = 0.7;
  // Lost: no emitted point for this long, µs (default 1000000 = 1 s; source `--reset_time` 1.0 s,
  // default 1.0 and 1.0 in Track_and_Predict.xml, wall clock there, event time here). JSON
  // "reset_time_us".
  int64_t reset_time_us = 1'000'000;
  // Time stamp of an emitted point (default kNewestEvent, as the source). JSON "stamp":
  // "newest" | "oldest".
  ComStamp stamp = ComStamp::kNewestEvent;

  // Throws evtraj::Error naming the offending field.
  void Validate() const;
};

// k = sqrt(2) erfinv(fraction) of the acquisition test (fraction in (0, 1)).
double ComActivationFactor(double activation_fraction);

// Online centre-of-mass tracker: one event at a time, O(1) per event while tracking (running
// sums), O(queue_events) per acquisition attempt, no allocation after construction.
// Thread-safety: one instance per event stream (it is mutable state), as Tracker.
class CenterOfMassTracker {
 public:
  CenterOfMassTracker(const CenterOfMassOptions& options, int width, int height);

  // Feeds one event (time-ordered); returns the emitted point, if this event makes one.
  std::optional<TrackPoint> Push(const Event& event);
  // Back to the initial state (acquiring on the whole sensor); counters to zero.
  void Reset();

  bool tracking() const { return tracking_; }
  // Times the target was declared lost (reset_time_us) since construction/Reset, and times it
  // was (re)acquired.
  int64_t losses() const { return losses_; }
  int64_t acquisitions() const { return acquisitions_; }
  // The current mean (the ROI centre), px.
  double u_px() const { return u_; }
  double v_px() const { return v_; }
  const CenterOfMassOptions& options() const { return options_; }

 private:
  struct Queued {
    int64_t t_us;
    int32_t x, y;
  };
  // Empties the queue and waits for queue_events events on the whole sensor.
  void StartAcquiring();
  void PushQueue(const Queued& q);
  const Queued& Oldest() const { return queue_[head_]; }
  const Queued& Newest() const { return queue_[(head_ + count_ - 1) % queue_.size()]; }
  std::optional<TrackPoint> Emit();

  CenterOfMassOptions options_;
  int width_;
  int height_;
  double k_;
  // Ring buffer of the queue, with exact integer sums of its coordinates.
  std::vector<Queued> queue_;
  size_t head_ = 0;
  size_t count_ = 0;
  int64_t sum_x_ = 0, sum_y_ = 0;
  // New in-ROI events still needed before the next computation.
  int needed_ = 0;
  bool tracking_ = false;
  bool emitted_ = false;
  double u_ = 0, v_ = 0;
  double last_u_ = 0, last_v_ = 0;
  // Time of the last emission or acquisition (the reset clock).
  int64_t clock_us_ = 0;
  int64_t losses_ = 0;
  int64_t acquisitions_ = 0;
};

}  // namespace evtraj
