// The recording system's timestamp error: a slowly varying offset added to the events' times.
//
// Why: the recorded tracker's points scatter 0.43 px along the motion around a smooth time course
// (a quadratic in time over 20 points), an ideal emulated sensor's 0.27 px, while across the
// motion both scatter 0.28 px (docs/calibration.md, "Timing"): the recorded events' times are off,
// not their positions. A per-event independent error would not show: the tracker averages 300
// events. An offset shared by events close in time (a readout that delivers and stamps them in
// bursts, a host clock that drifts against the sensor's) does, as the tracker stamps its points
// with an event's time.
#pragma once

#include <cstdint>

#include "evtraj/core/events/event.h"

namespace evtraj::emulator {

struct ClockJitterOptions {
  // Standard deviation of the offset, us. 0 (default): off, the events are untouched.
  double sigma_us = 0;
  // Its correlation time, us: an Ornstein-Uhlenbeck process (exp(-|dt| / correlation_us)).
  // Default 1000.
  double correlation_us = 1000;

  // Throws evtraj::Error naming the field: sigma_us in [0, 100000], correlation_us in [1, 1e7].
  void Validate() const;
};

// Adds the offset (sampled every correlation_us / 8, linear in between, from `seed`) to the time
// of every event of `events`, clamps the times to [t_begin_us, t_end_us] and re-sorts them
// (stable: events of equal time keep their order). Same seed, same events: same output.
void ApplyClockJitter(const ClockJitterOptions& options, uint64_t seed, int64_t t_begin_us,
                      int64_t t_end_us, EventPacket* events);

}  // namespace evtraj::emulator
