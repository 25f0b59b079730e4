// Each trajectory's own contrast thresholds, drawn around the pixel model's (off by default).
//
// Why: the tracker's lag, bounce rounding and jitter all follow the events per pixel crossing,
// which the contrast threshold sets; one fixed threshold trades them against each other and no
// value matches the recorded tracker on all three (docs/calibration.md, "Bounce shape"). Drawing
// the thresholds per throw is the other answer (domain randomisation): a synthetic set that spans
// the sensors the recorded one could be, so a model trained on it does not learn one of them.
#pragma once

#include <cstdint>

#include "evtraj/emulator/pixel_model.h"

namespace evtraj::emulator {

struct ThresholdSpreadOptions {
  // Standard deviation of log(threshold / nominal), one draw per trajectory shared by ON and
  // OFF, natural-log units. 0 (default): the nominal thresholds.
  double log_sigma = 0;
  // Standard deviation of the trajectory's log(ON / OFF) imbalance, split evenly between the two
  // (ON × exp(x/2), OFF × exp(-x/2)). 0 (default): no imbalance drawn.
  double polarity_log_sigma = 0;

  // Throws evtraj::Error naming the field: each in [0, 2].
  void Validate() const;
};

// `nominal` with its on_threshold and off_threshold drawn for one trajectory from `seed`; every
// other field unchanged, and unchanged thresholds when both spreads are 0. Same seed, same draw.
PixelModelOptions DrawThresholds(const ThresholdSpreadOptions& spread,
                                 const PixelModelOptions& nominal, uint64_t seed);

}  // namespace evtraj::emulator
