// `evtraj predict --end-point` (cmd_predict_endpoint.cc): the online end-point query along one
// trajectory, registered as options of `evtraj predict` (cmd_predict.cc).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>

namespace evtraj::app {

struct EndPointCommandOptions {
  bool enabled = false;
  // "direct" (an end-point model file), "rollout" (a seq2seq model folder) or "ballistic".
  std::string method;
  // The view the path ends in: the sensor inset by this many px on every side.
  double edge_margin_px = 0;
  // Ballistic: image gravity px/ms² and table line px (NaN = fitted per window / none),
  // restitution.
  double gravity_px_per_ms2 = std::numeric_limits<double>::quiet_NaN();
  double table_line_px = std::numeric_limits<double>::quiet_NaN();
  double restitution = 0.8;
  // Rollout: most windows rolled out per query.
  int max_windows = 20;
  // > 0: the predictor sees only the samples a spatial sampler (crossing, D px) releases, as in
  // the study, and answers at every point with its latest prediction (PredictAtTrackerPoints).
  double sample_d_px = 0;
};

// Adds --end-point and its options to the predict subcommand.
void AddEndPointOptions(CLI::App* predict, const std::shared_ptr<EndPointCommandOptions>& o);

// Reads `in_path` (a trajectory CSV, or a recorded .txt), predicts the end point at every sample
// and writes the CSV t_now_us,valid,u_end_px,v_end_px,time_left_ms,t_end_us to `out_path`; the
// score against the trajectory's last point (endpoint_metrics.h) goes to stderr.
void RunPredictEndPoint(const EndPointCommandOptions& o, const std::filesystem::path& model,
                        const std::filesystem::path& in_path, const std::filesystem::path& out_path,
                        int ball);

}  // namespace evtraj::app
