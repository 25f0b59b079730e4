#include "evtraj/core/learn/endpoint_windows.h"

#include <algorithm>
#include <cassert>

#include "evtraj/core/util/error.h"

namespace evtraj {

void EndPointInput(std::span<const TrackPoint> recent, int w_in, double* out) {
  assert(!recent.empty() && recent.size() <= static_cast<size_t>(w_in) + 1);
  const size_t n = recent.size();
  const bool full = n == static_cast<size_t>(w_in) + 1;
  // samples of the window: recent[first..n), left-padded to w_in with recent[first].
  const size_t first = full ? 1 : 0;
  const size_t real = n - first;
  const size_t pad = static_cast<size_t>(w_in) - real;
  for (size_t k = 0; k < static_cast<size_t>(w_in); ++k) {
    const size_t j = k < pad ? first : first + (k - pad);
    const TrackPoint& p = recent[j];
    double dt_ms = 0;
    if (k >= pad && j > 0) dt_ms = static_cast<double>(p.t_us - recent[j - 1].t_us) * 1e-3;
    out[3 * k] = p.u_px;
    out[3 * k + 1] = p.v_px;
    out[3 * k + 2] = dt_ms;
  }
}

WindowSet MakeEndPointWindows(const std::vector<Track>& tracks, int w_in,
                              std::span<const int32_t> ids, size_t min_points,
                              std::span<const TrackPoint> ends) {
  EVTRAJ_CHECK(w_in >= 1 && w_in <= 10000, "MakeEndPointWindows: w_in must be in [1, 10000], got ",
               w_in);
  EVTRAJ_CHECK(ids.empty() || ids.size() == tracks.size(), "MakeEndPointWindows: ", ids.size(),
               " ids for ", tracks.size(), " tracks");
  EVTRAJ_CHECK(ends.empty() || ends.size() == tracks.size(), "MakeEndPointWindows: ", ends.size(),
               " end points for ", tracks.size(), " tracks");
  WindowSet set;
  set.w_in = w_in;
  set.w_out = 1;
  for (size_t t = 0; t < tracks.size(); ++t) {
    const Track& track = tracks[t];
    if (track.size() < std::max<size_t>(min_points, 1)) continue;
    const TrackPoint& end = ends.empty() ? track.back() : ends[t];
    for (size_t i = 0; i < track.size(); ++i) {
      const size_t lo = i >= static_cast<size_t>(w_in) ? i - w_in : 0;
      const size_t at = set.inputs.size();
      set.inputs.resize(at + 3 * static_cast<size_t>(w_in));
      EndPointInput(std::span(track).subspan(lo, i + 1 - lo), w_in, set.inputs.data() + at);
      set.targets.push_back(end.u_px);
      set.targets.push_back(end.v_px);
      set.targets.push_back(static_cast<double>(end.t_us - track[i].t_us) * 1e-3);
      set.trajectory.push_back(ids.empty() ? static_cast<int32_t>(t) : ids[t]);
      set.t_now_us.push_back(track[i].t_us);
    }
  }
  return set;
}

}  // namespace evtraj
