#include "evtraj/emulator/clock_jitter.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "evtraj/core/util/error.h"
#include "evtraj/core/util/rng.h"

namespace evtraj::emulator {

void ClockJitterOptions::Validate() const {
  EVTRAJ_CHECK(std::isfinite(sigma_us) && sigma_us >= 0 && sigma_us <= 100'000,
               "clock jitter: sigma_us must be in [0, 100000] us, got ", sigma_us);
  EVTRAJ_CHECK(std::isfinite(correlation_us) && correlation_us >= 1 && correlation_us <= 1e7,
               "clock jitter: correlation_us must be in [1, 1e7] us, got ", correlation_us);
}

void ApplyClockJitter(const ClockJitterOptions& options, uint64_t seed, int64_t t_begin_us,
                      int64_t t_end_us, EventPacket* events) {
  if (options.sigma_us == 0 || events->empty()) return;
  // the offset on a grid from t_begin: exact OU steps, stationary from the first knot
  const double step_us = options.correlation_us / 8;
  const double rho = std::exp(-step_us / options.correlation_us);
  const double innovation = options.sigma_us * std::sqrt(1 - rho * rho);
  const auto knots =
      static_cast<size_t>(std::ceil(static_cast<double>(t_end_us - t_begin_us) / step_us)) + 2;
  Rng rng(seed);
  std::vector<double> offset(knots);
  offset[0] = options.sigma_us * rng.Normal();
  for (size_t k = 1; k < knots; ++k) offset[k] = rho * offset[k - 1] + innovation * rng.Normal();

  std::vector<Event> moved(events->begin(), events->end());
  for (Event& e : moved) {
    const double s = static_cast<double>(e.t_us - t_begin_us) / step_us;
    const auto k = std::min(static_cast<size_t>(std::max(s, 0.0)), knots - 2);
    const double f = std::clamp(s - static_cast<double>(k), 0.0, 1.0);
    const double d = offset[k] + f * (offset[k + 1] - offset[k]);
    e.t_us = std::clamp<int64_t>(e.t_us + std::llround(d), t_begin_us, t_end_us);
  }
  std::stable_sort(moved.begin(), moved.end(),
                   [](const Event& a, const Event& b) { return a.t_us < b.t_us; });
  events->Clear();
  events->Append(moved);
}

}  // namespace evtraj::emulator
