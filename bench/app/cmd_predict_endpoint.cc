#include <cstdio>
#include <sstream>

#include "app/predict_endpoint.h"
#include "evtraj/core/learn/endpoint_metrics.h"
#include "evtraj/core/learn/endpoint_predictor.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/track/recorded.h"
#include "evtraj/core/track/sampler.h"
#include "evtraj/core/track/track.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj::app {

void AddEndPointOptions(CLI::App* cmd, const std::shared_ptr<EndPointCommandOptions>& o) {
  cmd->add_flag("--end-point", o->enabled,
                "Predict the trajectory's end point and time left at every sample instead "
                "(CSV t_now_us,valid,u_end_px,v_end_px,time_left_ms,t_end_us)");
  cmd->add_option("--method", o->method,
                  "End point: direct (--model an end-point model JSON), rollout (--model a "
                  "seq2seq model folder) or ballistic (no model); default direct for an "
                  "end-point model file, else rollout")
      ->check(CLI::IsMember({"direct", "rollout", "ballistic"}));
  cmd->add_option("--edge-margin", o->edge_margin_px,
                  "End point: the view is the 304x240 sensor inset by this many px (the "
                  "recorded tracker loses the ball ~5 px before the edge)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--gravity", o->gravity_px_per_ms2,
                  "Ballistic: image gravity, px/ms^2 (default: fitted per window)");
  cmd->add_option("--table-line", o->table_line_px,
                  "Ballistic: table line y px for windows without a bounce (default: none)");
  cmd->add_option("--restitution", o->restitution, "Ballistic: restitution")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--max-windows", o->max_windows, "Rollout: most windows rolled out per query")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--sample-d", o->sample_d_px,
                  "End point: > 0 = the predictor sees the spatial samples every D px (crossing), "
                  "as in the study, and answers at every point with its latest prediction")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
}

void RunPredictEndPoint(const EndPointCommandOptions& o, const std::filesystem::path& model,
                        const std::filesystem::path& in_path, const std::filesystem::path& out_path,
                        int ball) {
  const Track track = in_path.extension() == ".txt" ? ReadRecordedTrajectory(in_path)
                                                    : ReadTrack(in_path, ball, true);
  EVTRAJ_CHECK(!track.empty(), in_path.string(), ": no samples");
  const double m = o.edge_margin_px;
  const EndPointRegion region{m, kAtisWidthPx - 1 - m, m, kAtisHeightPx - 1 - m};
  std::string method = o.method;
  if (method.empty()) {
    EVTRAJ_CHECK(!model.empty(), "predict --end-point: give --model, or --method ballistic");
    method =
        model.extension() == ".json" && model.filename() != "model.json" ? "direct" : "rollout";
  }
  std::unique_ptr<EndPointPredictor> predictor;
  if (method == "direct") {
    EVTRAJ_CHECK(!model.empty(), "predict --end-point --method direct: --model is required");
    predictor = std::make_unique<DirectEndPointPredictor>(LoadEndPointModel(model));
  } else if (method == "rollout") {
    EVTRAJ_CHECK(!model.empty(), "predict --end-point --method rollout: --model is required");
    RolloutEndPointOptions r;
    r.region = region;
    r.max_windows = o.max_windows;
    predictor = std::make_unique<RolloutEndPointPredictor>(LoadModel(model), r);
  } else {
    BallisticEndPointOptions b;
    b.region = region;
    b.ballistic.gravity_px_per_ms2 = o.gravity_px_per_ms2;
    b.ballistic.table_line_px = o.table_line_px;
    b.ballistic.restitution = o.restitution;
    predictor = std::make_unique<BallisticEndPointPredictor>(b);
  }
  std::vector<EndPointPrediction> pred;
  if (o.sample_d_px > 0) {
    SpatialSampler sampler(o.sample_d_px, SpatialMode::kCrossing);
    pred = PredictAtTrackerPoints(*predictor, sampler, track);
  } else {
    pred = PredictAlongTrack(*predictor, track);
  }
  std::ostringstream csv;
  csv.precision(10);
  csv << "t_now_us,valid,u_end_px,v_end_px,time_left_ms,t_end_us\n";
  for (size_t i = 0; i < track.size(); ++i) {
    const EndPointPrediction& q = pred[i];
    csv << track[i].t_us << ',' << (q.valid ? 1 : 0) << ',';
    if (q.valid) {
      csv << q.x_px << ',' << q.y_px << ',' << q.time_left_ms << ','
          << track[i].t_us + static_cast<int64_t>(std::llround(q.time_left_ms * 1e3));
    } else {
      csv << ",,,";
    }
    csv << '\n';
  }
  WriteFileAtomic(out_path, csv.str());
  const EndPointTrajectoryScore s = ScoreEndPointTrajectory(track, pred);
  std::fprintf(stderr,
               "predict --end-point (%s): %zu samples, %zu answered -> %s\n"
               "  against the last sample (%.1f, %.1f px): mean end-point error %.2f px, mean "
               "time-left error %.1f ms; by fifth %.1f / %.1f / %.1f / %.1f / %.1f px\n",
               method.c_str(), track.size(), s.answered, out_path.string().c_str(),
               track.back().u_px, track.back().v_px, s.mean_error_px, s.mean_time_left_error_ms,
               s.part_error_px[0], s.part_error_px[1], s.part_error_px[2], s.part_error_px[3],
               s.part_error_px[4]);
}

}  // namespace evtraj::app
