// Analytic bouncing throws for the end-point tests: a ball moving right to left at constant image
// speed under image-plane gravity, bouncing on a table line with a fixed restitution, tracked
// every `dt_us` until it passes x = 5 px (where the recorded tracker loses it). The end point and
// every bounce are known in closed form, independently of the predictors under test.
#pragma once

#include <cmath>
#include <cstdint>

#include "evtraj/core/track/track.h"
#include "evtraj/core/util/rng.h"

namespace evtraj::testing {

struct ThrowParams {
  double x0 = 295, y0 = 60;     // px
  double vx = -0.38, vy = 0.0;  // px/ms
  double g = 0.0035;            // px/ms², y down
  double table = 135;           // px
  double restitution = 0.8;
  int64_t dt_us = 4000;
  double end_x = 5;
};

inline Track AnalyticThrow(const ThrowParams& p) {
  Track track;
  double y = p.y0, vy = p.vy, t_ms = 0;
  const double dt = p.dt_us * 1e-3;
  for (int64_t k = 0;; ++k) {
    const double x = p.x0 + p.vx * t_ms;
    if (x < p.end_x) break;
    track.push_back({k * p.dt_us, x, y});
    // exact motion over one step, with the bounce inside the step when y reaches the table.
    double left = dt;
    while (left > 0) {
      const double disc = vy * vy + 2 * p.g * (p.table - y);
      const double hit = (-vy + std::sqrt(std::max(0.0, disc))) / p.g;  // time to the table
      if (hit > left) {
        y += vy * left + 0.5 * p.g * left * left;
        vy += p.g * left;
        break;
      }
      y = p.table;
      vy = -p.restitution * (vy + p.g * hit);
      if (hit <= 1e-9) {  // rolling on the table
        vy = 0;
        break;
      }
      left -= hit;
    }
    t_ms += dt;
  }
  return track;
}

inline ThrowParams RandomThrow(uint64_t seed) {
  Rng rng(seed);
  ThrowParams p;
  p.y0 = rng.Uniform(40, 90);
  p.vx = -rng.Uniform(0.3, 0.45);
  p.vy = rng.Uniform(-0.1, 0.15);
  return p;
}

}  // namespace evtraj::testing
