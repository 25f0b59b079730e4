// The recorded tracker's bias field on the synthetic tracks (config "tracker_bias"). Applied
// where the study loads the tracked throws rather than inside the track stage, so that the
// emulation is reused and studies without a field keep their keys; the throws' key becomes the
// track stage's key combined with the field's coefficients and this code. The track stage's
// tracker error (its summary) stays that of the tracker without the field.
#pragma once

#include <vector>

#include "stages.h"

namespace evtraj::study {

// Adds the config's field to every tracker point of `throws` (the ground truth is left alone) and
// gives `tracked` a key of its own that the field is part of. No-op without "tracker_bias".
// Throws evtraj::Error naming the field's file for an unreadable or malformed field.
void ApplyTrackerBias(const BenchConfig& config, StageOutput* tracked,
                      std::vector<TrackedThrow>* throws);

// The track stage's throws as the study uses them: LoadTracks, then ApplyTrackerBias (so
// `tracked` gets the throws' key). Every reader of the tracks for training goes through this.
std::vector<TrackedThrow> LoadStudyTracks(const BenchConfig& config, StageOutput* tracked);

}  // namespace evtraj::study
