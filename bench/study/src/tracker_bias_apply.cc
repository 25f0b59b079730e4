#include "tracker_bias_apply.h"

#include "evtraj/calib/tracker_bias.h"

namespace evtraj::study {

using json = nlohmann::json;

void ApplyTrackerBias(const BenchConfig& config, StageOutput* tracked,
                      std::vector<TrackedThrow>* throws) {
  if (config.tracker_bias.empty()) return;
  const calib::TrackerBiasField field = calib::ReadTrackerBias(config.tracker_bias);
  for (TrackedThrow& t : *throws) {
    for (TrackPoint& p : t.track) {
      const Eigen::Vector2d b = field.At(p.u_px, p.v_px);
      p.u_px += b.x();
      p.v_px += b.y();
    }
  }
  // the coefficients, not the file's bytes: its samples and comments do not change the tracks
  json coefficients = field.ToJson();
  coefficients.erase("samples");
  coefficients.erase("summary");
  tracked->key = KeyOf("tracker_bias", {{"tracks", tracked->key.hash}},
                       {{"field", json(coefficients)}}, {"calib", "stage_tracker_bias"});
}

std::vector<TrackedThrow> LoadStudyTracks(const BenchConfig& config, StageOutput* tracked) {
  std::vector<TrackedThrow> throws = LoadTracks(*tracked, config.dataset.throws);
  ApplyTrackerBias(config, tracked, &throws);
  return throws;
}

}  // namespace evtraj::study
