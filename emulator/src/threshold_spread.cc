#include "evtraj/emulator/threshold_spread.h"

#include <cmath>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"

namespace evtraj::emulator {

void ThresholdSpreadOptions::Validate() const {
  EVTRAJ_CHECK(std::isfinite(log_sigma) && log_sigma >= 0 && log_sigma <= 2,
               "threshold spread: log_sigma must be in [0, 2], got ", log_sigma);
  EVTRAJ_CHECK(
      std::isfinite(polarity_log_sigma) && polarity_log_sigma >= 0 && polarity_log_sigma <= 2,
      "threshold spread: polarity_log_sigma must be in [0, 2], got ", polarity_log_sigma);
}

PixelModelOptions DrawThresholds(const ThresholdSpreadOptions& spread,
                                 const PixelModelOptions& nominal, uint64_t seed) {
  spread.Validate();
  PixelModelOptions out = nominal;
  if (spread.log_sigma == 0 && spread.polarity_log_sigma == 0) return out;
  Rng rng(seed);
  // both normals are drawn whatever the sigmas, so one spread's draw does not shift the other's
  const double common = spread.log_sigma * rng.Normal();
  const double imbalance = spread.polarity_log_sigma * rng.Normal();
  out.on_threshold = nominal.on_threshold * std::exp(common + imbalance / 2);
  out.off_threshold = nominal.off_threshold * std::exp(common - imbalance / 2);
  return out;
}

}  // namespace evtraj::emulator
