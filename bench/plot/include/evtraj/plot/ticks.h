// Axis ticks: "nice" linear steps (1, 2, 5 × 10^k) and decade ticks for log axes, with labels.
#pragma once

#include <string>
#include <vector>

namespace evtraj::plot {

// The range an axis shows and the ticks drawn on it.
struct AxisTicks {
  double lo = 0;
  double hi = 1;
  std::vector<double> values;
  std::vector<std::string> labels;
};

// Linear ticks: a step of 1, 2 or 5 × 10^k giving about `target_count` ticks inside [lo, hi].
// When `expand` the range grows outward to the enclosing ticks (an axis that starts and ends on a
// tick). A degenerate range (lo == hi) is widened around the value. Requires finite lo <= hi.
AxisTicks LinearTicks(double lo, double hi, int target_count = 6, bool expand = false);

// Log ticks on [lo, hi] (0 < lo <= hi): the decades if that gives three ticks, else 1, 2 and
// 5 × 10^k, else (a range much narrower than a decade) linear nice ticks.
AxisTicks LogTicks(double lo, double hi);

// A tick label for `value` on an axis whose ticks are `step` apart: as many decimals as the step
// needs ("0.25", "10", "-3"), scientific form for very large or small magnitudes, never "-0".
std::string FormatTick(double value, double step);

}  // namespace evtraj::plot
