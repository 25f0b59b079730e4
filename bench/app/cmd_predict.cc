// `evtraj predict`: the asynchronous query over one trajectory file: after each new sample (once
// w_in + 1 have arrived) the next w_out points with their times of arrival, as a CSV.
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include "app/commands.h"
#include "app/predict_modes.h"
#include "evtraj/core/learn/async_predictor.h"
#include "evtraj/core/learn/model_file.h"
#include "evtraj/core/track/track.h"
#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj::app {

namespace {

struct PredictCommandOptions {
  std::filesystem::path model_dir;
  std::filesystem::path in_path;
  std::filesystem::path out_path;
  int ball = 0;
  // The open-benchmark modes (predict_modes.h).
  std::filesystem::path windows_dir;
  std::string set = "test";
  bool serve = false;
};

void RunPredict(const PredictCommandOptions& o) {
  const Seq2SeqModel model = LoadModel(o.model_dir);
  EVTRAJ_CHECK(!o.in_path.empty() + !o.windows_dir.empty() + o.serve == 1,
               "predict: give one of --in FILE, --windows DIR or --serve");
  if (o.serve) return ServePredictions(model);
  EVTRAJ_CHECK(!o.out_path.empty(), "predict: --out is required");
  if (!o.windows_dir.empty()) return PredictExportedSet(model, o.windows_dir, o.set, o.out_path);
  const Track track = ReadTrack(o.in_path, o.ball, true);
  AsyncPredictor predictor(model);
  std::ostringstream csv;
  csv.precision(10);
  csv << "t_now_us,k,t_us,u_px,v_px,toa_ms\n";
  size_t queries = 0;
  for (const TrackPoint& p : track) {
    const auto points = predictor.Push(p.t_us, p.u_px, p.v_px);
    if (points.empty()) continue;
    ++queries;
    for (size_t k = 0; k < points.size(); ++k) {
      csv << p.t_us << ',' << k + 1 << ',' << points[k].t_us << ',' << points[k].x_px << ','
          << points[k].y_px << ',' << points[k].toa_ms << '\n';
    }
  }
  WriteFileAtomic(o.out_path, csv.str());
  std::fprintf(stderr, "predict: %zu samples, %zu queries of %d points -> %s\n", track.size(),
               queries, model.shape.w_out, o.out_path.string().c_str());
}

}  // namespace

void AddPredictCommand(CLI::App& app) {
  auto o = std::make_shared<PredictCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "predict",
      "Asynchronous predictions along one trajectory file, as a CSV with columns "
      "t_now_us,k,t_us,u_px,v_px,toa_ms");
  cmd->add_option("--model", o->model_dir, "Model folder or its model.json (required)")->required();
  cmd->add_option("--in", o->in_path, "Trajectory CSV (t_us,u_px,v_px)");
  cmd->add_option("--out", o->out_path, "Predictions file to write");
  cmd->add_option("--ball", o->ball, "Ball index in a ground-truth file");
  cmd->add_option("--windows", o->windows_dir,
                  "Instead of --in: an export (evtraj export); writes a submission (.npz/.csv)");
  cmd->add_option("--set", o->set, "With --windows: the set predicted");
  cmd->add_flag("--serve", o->serve,
                "Serve the asynchronous predictor on stdin/stdout (evtraj score --online)");
  cmd->callback([o] { RunPredict(*o); });
}

}  // namespace evtraj::app
